#pragma once
// Rollouts on the GPU through the shared GpuBatcher: an iteration joins the next batch of all
// drones and returns with its new nominal sequence.
#include <vector>

#include "gpu_batcher.hpp"
#include "rollout_backend.hpp"

namespace mppi {

class CudaRolloutBackend final : public RolloutBackend {
 public:
  explicit CudaRolloutBackend(GpuBatcher& batcher) : batcher_(batcher) {}
  std::string name() const override { return "cuda"; }
  IterationStats improve(const core::RolloutProblem& problem, int rollouts, float lambda,
                         core::Control* updated_nominal) override;
  /// Keeps the rollout costs of every iteration (parity tests).
  void keepCosts(bool on) { keep_costs_ = on; }
  const std::vector<float>& lastCosts() const { return costs_; }

 private:
  GpuBatcher& batcher_;
  bool keep_costs_ = false;
  std::vector<float> costs_;
};

}  // namespace mppi
