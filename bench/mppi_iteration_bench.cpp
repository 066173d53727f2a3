// One MPPI iteration on the CPU backend (noise, rollouts, every cost term, weights, update),
// for K in {128, 512, 2048} x N in {10, 20, 40}, on one thread and on all threads.
#include <benchmark/benchmark.h>

#include <memory>
#include <thread>
#include <vector>

#include "server/mppi/cpu_rollout_backend.hpp"
#include "bench/iteration_scenario.hpp"

namespace {

using namespace mppi;

void BM_MppiIteration(benchmark::State& st) {
  const int rollouts = static_cast<int>(st.range(0));
  const int horizon = static_cast<int>(st.range(1));
  const int threads = st.range(2) == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : 1;
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  core::MppiSettings s;
  s.rollouts = rollouts;
  s.horizon_steps = horizon;
  ThreadPool pool(threads);
  CpuRolloutBackend backend(pool);
  MppiOptimizer opt(model, s, backend);
  bench::IterationScenario scenario(horizon);
  scenario.primitive_terms = st.range(3) != 0;
  for (auto _ : st) benchmark::DoNotOptimize(scenario.step(opt));
  st.counters["threads"] = threads;
  st.counters["rollout_steps_per_s"] =
      benchmark::Counter(static_cast<double>(rollouts) * horizon, benchmark::Counter::kIsRate | benchmark::Counter::kIsIterationInvariant);
}

void iterationArgs(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 0})
    for (int k : {128, 512, 2048})
      for (int n : {10, 20, 40}) b->Args({k, n, threads, 0});
  b->Args({512, 20, 1, 1});  // the primitive reference's terms, against K:512/N:20/all_threads:1/primitive:0
  b->ArgNames({"K", "N", "all_threads", "primitive"});
  b->Unit(benchmark::kMicrosecond);
  b->UseRealTime();
}

BENCHMARK(BM_MppiIteration)->Apply(iterationArgs);

}  // namespace

BENCHMARK_MAIN();
