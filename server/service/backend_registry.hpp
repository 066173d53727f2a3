#pragma once
// Which rollout backends this server can offer, and a factory for a session's backend.
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/mppi/gpu_batcher.hpp"
#include "server/mppi/rollout_backend.hpp"
#include "server/mppi/thread_pool.hpp"

namespace mppi::service {

class BackendRegistry {
 public:
  /// Sees every GPU batch, with the index of its GPU in the registry's list.
  using GpuObserver = std::function<void(int gpu, const BatchTiming&)>;
  /// Makes the batch runner of one CUDA ordinal (tests give fakes; default: CudaBatchRunner).
  using RunnerFactory = std::function<std::unique_ptr<BatchRunner>(int ordinal)>;

  /// `preferred` is "auto", "cpu" or "cuda". With "auto" or "cuda" the GPUs are probed and one
  /// GpuBatcher is started for each usable one of `gpus` (CUDA ordinals; empty: every visible
  /// device; an ordinal listed twice gets two batchers, which tests use to stand for two GPUs).
  /// A session on cuda goes to the GPU holding the least work (K x N) at its start. Throws
  /// std::invalid_argument for an ordinal this process does not see.
  BackendRegistry(ThreadPool& rollout_pool, std::string preferred, GpuObserver gpu_observer = {},
                  const CudaTuning& cuda_tuning = {}, std::vector<int> gpus = {}, RunnerFactory factory = {});
  /// CPU rollouts of bulk sessions (AdmissionLimits::bulk_work) run on this background pool;
  /// without one they share the rollout pool.
  void setBulkPool(ThreadPool* pool) { bulk_pool_ = pool; }

  std::vector<std::string> available() const;  ///< usable here, preferred first
  std::string defaultBackend() const;
  bool hasCuda() const { return !batchers_.empty(); }
  int gpuCount() const { return static_cast<int>(batchers_.size()); }
  /// The accelerators in use ("[0] NVIDIA H100 ...; [1] ..." with several), or why there is none.
  std::string deviceDescription() const { return device_; }
  /// One line per GPU in use: "cuda:ORDINAL NAME".
  std::vector<std::string> devices() const { return devices_; }
  /// Resolves "auto"/"" to the default; returns empty when the name is not available here.
  std::string resolve(const std::string& requested) const;
  /// `gpu`, when given, receives the index of the GPU a cuda session was placed on (-1 for cpu).
  std::unique_ptr<RolloutBackend> create(const std::string& resolved_name, const SessionShape& shape, bool bulk = false,
                                         int* gpu = nullptr) const;
  int cpuThreads() const { return pool_.threads(); }
  /// Shutdown: every CPU iteration in progress or to come throws SolveCancelled. (A GPU
  /// iteration at the work cap takes milliseconds; it is not interrupted.)
  void cancelSolves() { cancel_.store(true); }

 private:
  ThreadPool& pool_;
  ThreadPool* bulk_pool_ = nullptr;
  std::string preferred_;
  std::string device_;
  std::vector<std::string> devices_;
  std::vector<std::unique_ptr<GpuBatcher>> batchers_;
  mutable std::mutex placing_;  ///< a session's pick and reservation happen together
  std::atomic<bool> cancel_{false};
};

}  // namespace mppi::service
