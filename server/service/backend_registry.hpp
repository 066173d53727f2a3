#pragma once
// Which rollout backends this server can offer, and a factory for a session's backend.
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "server/mppi/gpu_batcher.hpp"
#include "server/mppi/rollout_backend.hpp"
#include "server/mppi/thread_pool.hpp"

namespace mppi::service {

class BackendRegistry {
 public:
  /// `preferred` is "auto", "cpu" or "cuda". With "auto" or "cuda" the GPU is probed and, when
  /// usable, one GpuBatcher is started for all sessions; `gpu_observer` sees every batch.
  BackendRegistry(ThreadPool& rollout_pool, std::string preferred, GpuBatcher::BatchObserver gpu_observer = {},
                  const CudaTuning& cuda_tuning = {});
  /// CPU rollouts of bulk sessions (AdmissionLimits::bulk_work) run on this background pool;
  /// without one they share the rollout pool.
  void setBulkPool(ThreadPool* pool) { bulk_pool_ = pool; }

  std::vector<std::string> available() const;  ///< usable here, preferred first
  std::string defaultBackend() const;
  bool hasCuda() const { return batcher_ != nullptr; }
  /// The accelerator in use, or why there is none.
  std::string deviceDescription() const { return device_; }
  /// Resolves "auto"/"" to the default; returns empty when the name is not available here.
  std::string resolve(const std::string& requested) const;
  std::unique_ptr<RolloutBackend> create(const std::string& resolved_name, const SessionShape& shape,
                                         bool bulk = false) const;
  int cpuThreads() const { return pool_.threads(); }
  /// Shutdown: every CPU iteration in progress or to come throws SolveCancelled. (A GPU
  /// iteration at the work cap takes milliseconds; it is not interrupted.)
  void cancelSolves() { cancel_.store(true); }

 private:
  ThreadPool& pool_;
  ThreadPool* bulk_pool_ = nullptr;
  std::string preferred_;
  std::string device_;
  std::unique_ptr<GpuBatcher> batcher_;
  std::atomic<bool> cancel_{false};
};

}  // namespace mppi::service
