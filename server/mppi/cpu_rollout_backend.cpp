#include "server/mppi/cpu_rollout_backend.hpp"

namespace mppi {

IterationStats CpuRolloutBackend::improve(const core::RolloutProblem& problem, core::Control* updated_nominal) {
  const int n = problem.horizon_steps;
  const int rollouts = problem.rollouts;
  const float lambda = problem.lambda;
  const size_t k_total = static_cast<size_t>(rollouts);
  if (costs_.size() != k_total) {
    costs_.resize(k_total);
    weights_.resize(k_total);
  }
  if (controls_.size() != k_total * n) controls_.resize(k_total * n);

  // Chunks of 16 rollouts: small enough to balance over threads, large enough to amortize.
  const auto cancelled = [this] { return cancel_ && cancel_->load(std::memory_order_relaxed); };
  pool_.parallelFor(rollouts, 16, [&](int begin, int end) {
    if (cancelled()) return;  // a chunk is at most 16 rollouts: shutdown waits for little
    for (int k = begin; k < end; ++k)
      costs_[k] = core::rollout(problem, static_cast<std::uint32_t>(k), &controls_[static_cast<size_t>(k) * n]);
  });

  if (cancelled()) throw SolveCancelled();

  IterationStats stats;
  stats.nominal_cost = costs_[0];
  stats.weights = core::computeWeights(costs_.data(), rollouts, lambda, weights_.data());

  // Eq. 2.9 with the clamped disturbances: u_nom + sum_k w_k (u_k - u_nom) = sum_k w_k u_k.
  for (int j = 0; j < n; ++j) updated_nominal[j] = core::Control{};
  for (int k = 0; k < rollouts; ++k) {
    const float w = weights_[k];
    if (w <= 0.0f) continue;  // with the thesis's lambda almost every weight is exactly zero
    const core::Control* u = &controls_[static_cast<size_t>(k) * n];
    for (int j = 0; j < n; ++j) updated_nominal[j] = updated_nominal[j] + w * u[j];
  }
  return stats;
}

}  // namespace mppi
