// One MPPI iteration on the CUDA backend, measured on the host from state in to new nominal out
// (the thesis's Figure 5.2 sweep as a table), with the floor it is compared against.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "bench/cuda_floor.hpp"
#include "bench/iteration_scenario.hpp"
#include "server/mppi/cuda_rollout_backend.hpp"

namespace {

using namespace mppi;

struct Timing {
  double median_us, p99_us;
};

Timing timeIteration(GpuBatcher& batcher, int rollouts, int horizon, int iterations, bool primitive_terms,
                     float lambda) {
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  core::MppiSettings s;
  s.lambda = lambda;
  s.rollouts = rollouts;
  s.horizon_steps = horizon;
  CudaRolloutBackend backend(batcher, {rollouts, {horizon, 2, 4}});
  MppiOptimizer opt(model, s, backend);
  bench::IterationScenario scenario(horizon);
  scenario.primitive_terms = primitive_terms;
  std::vector<double> host;
  for (int i = 0; i < iterations + 100; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    scenario.step(opt);
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (i >= 100) host.push_back(us);
  }
  std::sort(host.begin(), host.end());
  return {host[host.size() / 2], host[host.size() * 99 / 100]};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cuda_iteration_bench: one MPPI iteration on the GPU, state in -> nominal out, K x N sweep"};
  int iterations = 2000;
  std::vector<int> ks{128, 256, 512, 1024, 4096, 16384, 65536}, ns{10, 20, 40};
  app.add_option("--iterations", iterations, "timed iterations per cell")->capture_default_str();
  app.add_option("--rollouts", ks, "K values");
  app.add_option("--horizons", ns, "N values");
  int phases_k = 512;
  app.add_option("--phases-rollouts", phases_k, "K of the N=20 cell whose phases inside the kernel are printed")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bool primitive_terms = false;
  app.add_flag("--primitive-terms", primitive_terms, "the primitive reference's terms in the rollouts (c^pi, Eq. 4.9)");
  float lambda = core::MppiSettings{}.lambda;
  app.add_option("--lambda", lambda,
                 "temperature (the default's; the thesis's 1e-5 leaves almost one rollout with a weight)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CudaTuning tuning;
  app.add_flag("!--regenerate-inputs", tuning.store_inputs,
               "the update regenerates the inputs from their noise instead of reading them back from shared memory");
  app.add_flag("!--no-split", tuning.split_rollouts, "one rollout a thread always (no split rollouts)");
  app.add_option("--block-threads", tuning.block_threads, "CUDA threads per block")
      ->capture_default_str()
      ->check(CLI::IsMember({32, 64, 128}));
  app.add_option("--input", tuning.input_path, "auto, copy or mapped")
      ->transform(CLI::CheckedTransformer(std::map<std::string, CudaInputPath>{
          {"auto", CudaInputPath::kAuto}, {"copy", CudaInputPath::kCopy}, {"mapped", CudaInputPath::kMapped}}))
      ->default_str("auto");
  CLI11_PARSE(app, argc, argv);

  const CudaDeviceInfo info = probeCudaDevice();
  if (!info.available) {
    std::fprintf(stderr, "cuda_iteration_bench: %s\n", info.description.c_str());
    return 1;
  }
  std::vector<BatchTiming> timings;  // since the last clear()
  GpuBatcher batcher(std::make_unique<CudaBatchRunner>(tuning), [&](const BatchTiming& t) { timings.push_back(t); });
  std::printf("device: %s, %d threads a block, lambda %g, inputs %s, rollouts %s\n\n", info.description.c_str(),
              tuning.block_threads, lambda, tuning.store_inputs ? "stored" : "regenerated",
              tuning.split_rollouts ? "split where they fit" : "one a thread");
  std::printf("| K \\ N |");
  for (int n : ns) std::printf(" N=%d median [us] | N=%d p99 [us] |", n, n);
  std::printf("\n| --- |");
  for (size_t i = 0; i < ns.size(); ++i) std::printf(" --- | --- |");
  std::printf("\n");
  for (int k : ks) {
    std::printf("| %d |", k);
    for (int n : ns) {
      timings.clear();
      const Timing t = timeIteration(batcher, k, n, k >= 16384 ? iterations / 4 : iterations, primitive_terms, lambda);
      std::printf(" %.1f | %.1f |", t.median_us, t.p99_us);
      std::fflush(stdout);
    }
    std::printf("\n");
  }

  // The floor of the K=512, N=20 cell and how far the measurement is from it.
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  const int n = 20;
  const int bytes = static_cast<int>(sizeof(core::RolloutProblem) + n * (sizeof(core::Control) + sizeof(core::State)));
  const bench::CudaFloor f = bench::measureCudaFloor(model, n, bytes);
  timings.clear();
  const Timing t = timeIteration(batcher, phases_k, n, iterations, primitive_terms, lambda);
  auto median_of = [&](double BatchTiming::*field) {
    std::vector<double> v;
    for (const auto& b : timings) v.push_back(b.*field * 1e6);
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  // The floor: launching a kernel and seeing its flag on the host, plus one rollout's sequential
  // chain (small batches travel in the launch's parameters, so no input round trip is added).
  const double floor_us = f.launch_flag_us + f.chain_us;
  std::printf("\nK=%d N=20: measured median %.1f us (p99 %.1f us); median device time of the batch %.1f us\n", phases_k,
              t.median_us, t.p99_us, median_of(&BatchTiming::gpu_s));
  std::printf("| inside the batch kernel (from the first block start, %%globaltimer) | median [us] |\n| --- | --- |\n");
  std::printf("| last block has its inputs in shared memory | %.1f |\n", median_of(&BatchTiming::staged_s));
  std::printf("| last block has its rollouts and partial sums | %.1f |\n", median_of(&BatchTiming::rolled_out_s));
  std::printf("| the drone's update combined and written to host memory | %.1f |\n",
              median_of(&BatchTiming::combined_s));
  std::printf("| batch published (device time) | %.1f |\n\n", median_of(&BatchTiming::gpu_s));
  std::printf("| floor component | median [us] |\n| --- | --- |\n");
  std::printf("| empty kernel, launch + cudaStreamSynchronize | %.1f |\n", f.launch_sync_us);
  std::printf("| kernel writing a mapped flag, launch + host spin | %.1f |\n", f.launch_flag_us);
  std::printf("| the same, 16 blocks first reading %d B of mapped host memory | %.1f |\n", bytes, f.mapped_read_us);
  std::printf("| %d B copied each way + sync (the design this replaced) | %.1f |\n", bytes, f.copies_us);
  std::printf("| one warp's rollout chain, N=%d (in-kernel time; SM clock %.2f GHz) | %.1f |\n", n, f.sm_ghz,
              f.chain_us);
  std::printf("| drawing the N perturbed inputs alone | %.1f |\n", f.noise_chain_us);
  std::printf("| the chain of core::step alone, no noise or costs | %.1f |\n", f.dynamics_chain_us);
  std::printf("floor = launch + flag %.1f + rollout chain %.1f = %.1f us; measured / floor = %.2f\n", f.launch_flag_us,
              f.chain_us, floor_us, t.median_us / floor_us);
  return 0;
}
