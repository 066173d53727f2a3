#pragma once
// Alg. 1 / Eq. 2.7-2.8: softmax weights of the rollout costs, shifted by the minimum cost so
// that exp() never overflows and the best rollout always has weight exp(0) = 1 before
// normalization (with lambda -> 0 the weights become the indicator of the best rollout).
#include <cmath>

#include "core/host_device.hpp"

namespace mppi::core {

MPPI_HD float unnormalizedWeight(float cost, float min_cost, float lambda) {
  return expf(-(cost - min_cost) / lambda);
}

struct WeightSummary {
  float min_cost = 0.0f;
  float normalizer = 0.0f;        ///< eta, Eq. 2.7
  float effective_samples = 0.0f; ///< 1 / sum(w^2): how many rollouts the update averages
  int best_rollout = 0;
};

/// Writes normalized weights for K costs; non-finite costs get weight zero.
inline WeightSummary computeWeights(const float* costs, int count, float lambda, float* weights) {
  WeightSummary s;
  s.min_cost = INFINITY;
  for (int k = 0; k < count; ++k) {
    if (std::isfinite(costs[k]) && costs[k] < s.min_cost) {  // a -inf cost is not a candidate either
      s.min_cost = costs[k];
      s.best_rollout = k;
    }
  }
  double eta = 0.0;
  for (int k = 0; k < count; ++k) {
    const float w = std::isfinite(costs[k]) ? unnormalizedWeight(costs[k], s.min_cost, lambda) : 0.0f;
    weights[k] = w;
    eta += w;
  }
  double sum_sq = 0.0;
  const float inv = static_cast<float>(1.0 / eta);
  for (int k = 0; k < count; ++k) {
    weights[k] *= inv;
    sum_sq += static_cast<double>(weights[k]) * weights[k];
  }
  s.normalizer = static_cast<float>(eta);
  s.effective_samples = static_cast<float>(1.0 / sum_sq);
  return s;
}

}  // namespace mppi::core
