#pragma once
// Rollouts on the GPU through the shared GpuBatcher: an iteration joins the next batch of all
// drones and returns with its new nominal sequence.
#include "server/mppi/gpu_batcher.hpp"
#include "server/mppi/rollout_backend.hpp"

namespace mppi {

class CudaRolloutBackend final : public RolloutBackend {
 public:
  /// Reserves device memory for a session of this shape for the backend's lifetime.
  CudaRolloutBackend(GpuBatcher& batcher, const SessionShape& shape) : batcher_(batcher), shape_(shape) {
    batcher_.reserveSession(shape_);
  }
  ~CudaRolloutBackend() override { batcher_.releaseSession(shape_); }
  CudaRolloutBackend(const CudaRolloutBackend&) = delete;
  CudaRolloutBackend& operator=(const CudaRolloutBackend&) = delete;
  std::string name() const override { return "cuda"; }
  IterationStats improve(const core::RolloutProblem& problem, core::Control* updated_nominal) override;

 private:
  GpuBatcher& batcher_;
  SessionShape shape_;
};

}  // namespace mppi
