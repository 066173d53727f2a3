#include "core/noise.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mppi {
namespace {

TEST(Noise, SameKeyAndCounterGiveTheSameSample) {
  const core::Control std_dev{2.0f, {1.0f, 1.0f, 0.5f}};
  const auto key = core::noiseKey(42, 7);
  const auto a = core::sampleControlNoise(key, 3, 5, std_dev);
  const auto b = core::sampleControlNoise(key, 3, 5, std_dev);
  EXPECT_EQ(a.thrust, b.thrust);
  EXPECT_EQ(a.body_rate.z, b.body_rate.z);
  const auto c = core::sampleControlNoise(core::noiseKey(42, 8), 3, 5, std_dev);
  EXPECT_NE(a.thrust, c.thrust);
}

TEST(Noise, ChannelsAreStandardNormalAndUncorrelated) {
  const core::Control unit{1.0f, {1.0f, 1.0f, 1.0f}};
  const auto key = core::noiseKey(1, 0);
  double sum[4] = {}, sq[4] = {}, cross01 = 0.0, lag = 0.0;
  const int n = 200000;
  float prev = 0.0f;
  for (int i = 0; i < n; ++i) {
    const auto u = core::sampleControlNoise(key, static_cast<std::uint32_t>(i / 50), static_cast<std::uint32_t>(i % 50), unit);
    const float v[4] = {u.thrust, u.body_rate.x, u.body_rate.y, u.body_rate.z};
    for (int c = 0; c < 4; ++c) {
      sum[c] += v[c];
      sq[c] += static_cast<double>(v[c]) * v[c];
    }
    cross01 += static_cast<double>(v[0]) * v[1];
    lag += static_cast<double>(v[0]) * prev;
    prev = v[0];
  }
  for (int c = 0; c < 4; ++c) {
    EXPECT_NEAR(sum[c] / n, 0.0, 0.01) << "channel " << c;        // ~4.5 sigma of the mean
    EXPECT_NEAR(sq[c] / n, 1.0, 0.015) << "channel " << c;
  }
  EXPECT_NEAR(cross01 / n, 0.0, 0.01);
  EXPECT_NEAR(lag / n, 0.0, 0.01);
}

}  // namespace
}  // namespace mppi
