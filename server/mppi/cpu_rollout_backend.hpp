#pragma once
// Rollouts on the CPU: K rollouts split over a shared thread pool, then the weighting and the
// update on the calling thread. Deterministic for a seed whatever the thread count, because the
// noise is counter-based (core/noise.hpp) and every rollout writes only its own slots.
#include <atomic>
#include <vector>

#include "server/mppi/rollout_backend.hpp"
#include "server/mppi/thread_pool.hpp"

namespace mppi {

class CpuRolloutBackend final : public RolloutBackend {
 public:
  /// `cancel` (optional): once true, an iteration in progress stops at its next chunk of
  /// rollouts and throws SolveCancelled.
  explicit CpuRolloutBackend(ThreadPool& pool, const std::atomic<bool>* cancel = nullptr)
      : pool_(pool), cancel_(cancel) {}
  std::string name() const override { return "cpu"; }
  IterationStats improve(const core::RolloutProblem& problem, core::Control* updated_nominal) override;

  /// Costs of the last iteration's rollouts (for tests and parity checks).
  const std::vector<float>& lastCosts() const { return costs_; }

 private:
  ThreadPool& pool_;
  const std::atomic<bool>* cancel_;
  // Sized on the first iteration and whenever K or N change, never per step otherwise.
  std::vector<float> costs_;
  std::vector<float> weights_;
  std::vector<core::Control> controls_;  ///< K x N clamped inputs
};

}  // namespace mppi
