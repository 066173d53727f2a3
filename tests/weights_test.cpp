#include "core/weights.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

namespace mppi {
namespace {

TEST(Weights, SumToOneAndFavourLowCost) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> cost(100.0f, 200.0f);
  std::vector<float> costs(512), w(512);
  for (auto& c : costs) c = cost(rng);
  const auto s = core::computeWeights(costs.data(), 512, 10.0f, w.data());
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-5);
  const int best = static_cast<int>(std::min_element(costs.begin(), costs.end()) - costs.begin());
  EXPECT_EQ(s.best_rollout, best);
  EXPECT_EQ(std::max_element(w.begin(), w.end()) - w.begin(), best);
  EXPECT_GT(s.effective_samples, 1.0f);
}

TEST(Weights, LambdaToZeroPicksTheBestRollout) {
  const std::vector<float> costs{5.0f, 3.0f, 3.001f, 9.0f};
  std::vector<float> w(4);
  core::computeWeights(costs.data(), 4, 1e-6f, w.data());
  EXPECT_FLOAT_EQ(w[1], 1.0f);
  EXPECT_FLOAT_EQ(w[0] + w[2] + w[3], 0.0f);
}

TEST(Weights, LargeLambdaAveragesUniformly) {
  const std::vector<float> costs{5.0f, 3.0f, 4.0f, 9.0f};
  std::vector<float> w(4);
  const auto s = core::computeWeights(costs.data(), 4, 1e6f, w.data());
  for (float x : w) EXPECT_NEAR(x, 0.25f, 1e-5f);
  EXPECT_NEAR(s.effective_samples, 4.0f, 1e-3f);
}

TEST(Weights, ShiftByMinimumKeepsHugeCostsFinite) {
  // Without the shift (Eq. 2.8), exp(-1e6 / 1e-5) underflows every weight to zero.
  const std::vector<float> costs{1e6f, 1e6f + 1e-1f};
  std::vector<float> w(2);
  core::computeWeights(costs.data(), 2, 1e-5f, w.data());
  EXPECT_FLOAT_EQ(w[0], 1.0f);
  EXPECT_TRUE(std::isfinite(w[1]));
}

TEST(Weights, NonFiniteCostsGetZeroWeight) {
  const std::vector<float> costs{NAN, 2.0f, INFINITY, 2.0f};
  std::vector<float> w(4);
  core::computeWeights(costs.data(), 4, 1.0f, w.data());
  EXPECT_FLOAT_EQ(w[0], 0.0f);
  EXPECT_FLOAT_EQ(w[2], 0.0f);
  EXPECT_NEAR(w[1], 0.5f, 1e-6f);
}

TEST(Weights, MinusInfinityIsNotTheBestCost) {  // as on the GPU: a diverged rollout never wins
  const std::vector<float> costs{-INFINITY, 3.0f, 5.0f};
  std::vector<float> w(3);
  const core::WeightSummary s = core::computeWeights(costs.data(), 3, 1.0f, w.data());
  EXPECT_EQ(s.best_rollout, 1);
  EXPECT_FLOAT_EQ(s.min_cost, 3.0f);
  EXPECT_FLOAT_EQ(w[0], 0.0f);
  EXPECT_GT(w[1], w[2]);
}

}  // namespace
}  // namespace mppi
