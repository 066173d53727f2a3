// One MPPI iteration on the CPU backend (noise, rollouts, every cost term, weights, update),
// for K in {128, 512, 2048} x N in {10, 20, 40}, on one thread and on all threads.
#include <benchmark/benchmark.h>

#include <memory>
#include <thread>
#include <vector>

#include "mppi/cpu_rollout_backend.hpp"
#include "mppi/linear_waypoint_reference.hpp"
#include "mppi/mppi_optimizer.hpp"

namespace {

using namespace mppi;

void BM_MppiIteration(benchmark::State& st) {
  const int rollouts = static_cast<int>(st.range(0));
  const int horizon = static_cast<int>(st.range(1));
  const int threads = st.range(2) == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : 1;
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  MppiSettings s;
  s.rollouts = rollouts;
  s.horizon = horizon;
  ThreadPool pool(threads);
  CpuRolloutBackend backend(pool);
  MppiOptimizer opt(model, s, backend);
  // A realistic task: waypoints ahead (the reward is live) and four obstacles (Eq. 5.1 evaluated).
  const std::vector<core::Vec3> waypoints{{0.8f, 0.2f, 5.0f}, {3.0f, 2.0f, 6.0f}, {6.0f, 0.0f, 5.0f}};
  std::vector<core::Cylinder> obstacles;
  for (int i = 0; i < 4; ++i) obstacles.push_back({1.5f * static_cast<float>(i), 3.0f, 0.4f, 0.0f, 10.0f});
  LinearWaypointReference ref({0.0f, 0.0f, 5.0f}, waypoints, 6.0f, 1.5f);
  std::vector<core::State> samples(static_cast<size_t>(horizon));
  core::State x;
  x.position = {0.0f, 0.0f, 5.0f};
  x.velocity = {2.0f, 0.5f, 0.0f};
  for (auto _ : st) {
    ref.advance(x, s.control_period_s);
    ref.sample(s.step_s, horizon, samples.data());
    auto out = opt.iterate(x, samples.data(), waypoints, 0, obstacles);
    benchmark::DoNotOptimize(out);
  }
  st.counters["threads"] = threads;
  st.counters["rollout_steps_per_s"] =
      benchmark::Counter(static_cast<double>(rollouts) * horizon, benchmark::Counter::kIsRate | benchmark::Counter::kIsIterationInvariant);
}

void iterationArgs(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 0})
    for (int k : {128, 512, 2048})
      for (int n : {10, 20, 40}) b->Args({k, n, threads});
  b->ArgNames({"K", "N", "all_threads"});
  b->Unit(benchmark::kMicrosecond);
  b->UseRealTime();
}

BENCHMARK(BM_MppiIteration)->Apply(iterationArgs);

}  // namespace

BENCHMARK_MAIN();
