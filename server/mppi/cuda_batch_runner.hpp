#pragma once
// MPPI iterations of many drones in one GPU launch. This header has no CUDA types, so the rest
// of the server includes it in every build; without CUDA the runner reports no device.
//
// One run(): the problems written into mapped host memory, one kernel over (drones x rollouts)
// that reads them, runs the rollouts and costs and reduces the weighting (Eq. 2.7-2.9) on the
// device, and writes the new nominals straight back into mapped host memory; the host waits
// for the batch's sequence number. Details in cuda_batch_kernel.cuh and docs/gpu.md.
#include <memory>
#include <string>
#include <vector>

#include "server/mppi/problem_layout.hpp"
#include "server/mppi/rollout_backend.hpp"

namespace mppi {

struct CudaDeviceInfo {
  bool available = false;
  std::string description;  ///< "NVIDIA H100 80GB HBM3 (sm_90, 132 SMs)" or why there is none
  int multiprocessors = 0;
};

/// Looks for a usable CUDA device (ordinal 0 unless named). Never throws.
CudaDeviceInfo probeCudaDevice(int ordinal = 0);
/// How many CUDA devices this process sees (CUDA_VISIBLE_DEVICES applies); 0 without any.
int cudaDeviceCount();

/// How the drones' regions reach the kernel. kAuto: inside the launch's parameters when they
/// fit (cuda::kInlineBytes), else one host-to-device copy before the kernel. kMapped: the
/// kernel reads them from mapped host memory (slower; kept for measurement, docs/gpu.md
/// "Inputs"). kCopy: always the copy.
enum class CudaInputPath { kAuto, kMapped, kCopy };

/// Tuning of the CUDA runner (mppi-server --cuda-block-threads, --cuda-input).
struct CudaTuning {
  /// Threads a block: 128 = four warps, one on each of an SM's four schedulers, and K = 512
  /// makes 4 partials to combine; the fastest of 32, 64, 128 on an H100 (docs/gpu.md, "Block size").
  int block_threads = 128;
  CudaInputPath input_path = CudaInputPath::kAuto;
  /// Keep each rollout's applied inputs in shared memory for the weighted update where they fit
  /// (else, and with false, the update regenerates them from their noise counters): the same
  /// bits either way, false only to measure the difference (docs/gpu.md, "Stored inputs").
  bool store_inputs = true;
  int device = 0;  ///< the CUDA ordinal this runner launches on (mppi-server --gpus)
  /// Split each block's 32 rollouts over its warps (inputs by all, dynamics on one, costs on
  /// another) where the batch's blocks then still fit one per multiprocessor and the states fit
  /// in shared memory; 64 and 128 threads only (docs/gpu.md, "Split rollouts"). False: one
  /// rollout per thread always, to measure the difference.
  bool split_rollouts = true;
};

/// Empty when valid, else what is wrong.
inline std::string validateCudaTuning(const CudaTuning& t) {
  if (t.block_threads != 32 && t.block_threads != 64 && t.block_threads != 128)
    return "CUDA block threads must be 32, 64 or 128";
  return {};
}

/// One drone's share of a batch; K and lambda travel in the problem.
struct BatchItem {
  const core::RolloutProblem* problem = nullptr;  ///< host pointers
  core::Control* updated_nominal = nullptr;       ///< problem->horizon_steps entries, written by run()
  IterationStats* stats = nullptr;
  float* costs = nullptr;  ///< optional: receives the K rollout costs
};

struct BatchTiming {
  double gpu_s = 0.0;  ///< device time of the batch: first block start to last block end
  int drones = 0;
  bool split = false;  ///< the batch's rollouts were split over each block's warps
  /// The regions' path: in the launch's parameters, copied to the device, else mapped.
  bool inline_input = false, copy_input = false;
  /// From the first block start until the last block had staged its inputs, finished its
  /// rollouts and partial sums, and combined its drone's update.
  double staged_s = 0.0, rolled_out_s = 0.0, combined_s = 0.0;
  // Filled by GpuBatcher, not by the runner (where the host's time goes, docs/fleet.md):
  double host_s = 0.0;           ///< the leader's wall time around run(): copies, launch, wait
  std::vector<double> waited_s;  ///< per drone of the batch: submitted -> its batch started
};

/// What the runner sizes its memory for: the open sessions together (any of them may share one
/// batch) and the largest of each per-session array.
struct BatchCapacity {
  int drones = 0;
  long rollouts = 0;     ///< sum over sessions
  ProblemDims max_dims;  ///< the largest of each array over sessions
};

/// Runs a batch of drones' iterations; the CUDA runner is the real one, tests use fakes.
class BatchRunner {
 public:
  virtual ~BatchRunner() = default;
  /// Sizes memory for this much work, so that run() never allocates while it stays within it
  /// (called when sessions start).
  virtual void reserve(const BatchCapacity& capacity) = 0;
  /// Runs the batch; throws std::runtime_error on failure.
  virtual void run(BatchItem* items, int count) = 0;
  virtual BatchTiming lastTiming() const = 0;
  virtual const CudaDeviceInfo& device() const = 0;
};

class CudaBatchRunner final : public BatchRunner {
 public:
  /// Throws std::runtime_error when no usable device is present, std::invalid_argument for bad tuning.
  explicit CudaBatchRunner(const CudaTuning& tuning = {});
  ~CudaBatchRunner() override;
  CudaBatchRunner(const CudaBatchRunner&) = delete;
  CudaBatchRunner& operator=(const CudaBatchRunner&) = delete;

  void reserve(const BatchCapacity& capacity) override;
  void run(BatchItem* items, int count) override;
  BatchTiming lastTiming() const override;
  const CudaDeviceInfo& device() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mppi
