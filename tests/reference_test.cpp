#include "server/mppi/input_smoother.hpp"
#include "server/mppi/linear_waypoint_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/waypoint_progress.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

TEST(LinearWaypointReference, MovesAtTheSetSpeedAlongThePath) {
  LinearWaypointReference ref({0, 0, 0}, {{10, 0, 0}, {10, 10, 0}}, 2.0f, 100.0f);
  std::vector<core::State> out(5);
  ref.sample(0.1f, 5, out.data());
  EXPECT_NEAR(out[4].position.x, 1.0f, 1e-5f);  // 0.5 s at 2 m/s
  EXPECT_NEAR(out[4].velocity.x, 2.0f, 1e-5f);
  for (int i = 0; i < 60; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.1f);
  EXPECT_NEAR(ref.progress(), 12.0f, 1e-4f);
  EXPECT_NEAR(ref.pointAt(ref.progress()).y, 2.0f, 1e-4f);  // round the corner
}

TEST(LinearWaypointReference, NeverLeadsTheDroneByMoreThanMaxLead) {
  LinearWaypointReference ref({0, 0, 0}, {{100, 0, 0}}, 10.0f, 1.5f);
  for (int i = 0; i < 100; ++i) ref.advance(test::stateAt({0.0f, 0.3f, 0.0f}), 0.01f);  // drone stuck at x=0
  EXPECT_NEAR(ref.progress(), 1.5f, 1e-4f);
}

TEST(LinearWaypointReference, WaitsAtAWaypointUntilItIsPassedAndStopsAtTheEnd) {
  LinearWaypointReference ref({0, 0, 0}, {{1, 0, 0}, {2, 0, 0}}, 1.0f, 1.5f);
  ref.holdAtWaypoint(0);
  for (int i = 0; i < 300; ++i) ref.advance(test::stateAt({0.5f, 0, 0}), 0.01f);
  ref.advance(test::stateAt({-5, 0, 0}), 0.01f);  // then far away
  EXPECT_NEAR(ref.progress(), 1.0f, 1e-4f);
  std::vector<core::State> out(3);
  ref.sample(0.5f, 3, out.data());
  EXPECT_NEAR(out[2].position.x, 1.0f, 1e-4f);  // a far drone sees the reference stop there
  EXPECT_FLOAT_EQ(out[2].velocity.x, 0.0f);
  ref.holdAtWaypoint(1);
  for (int i = 0; i < 300; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.01f);
  EXPECT_NEAR(ref.progress(), 2.0f, 1e-4f);
}

TEST(PathSpeedProfile, WithoutAnAccelerationLimitTheSpeedIsTheCruiseSpeedThroughout) {
  const PathSpeedProfile p({{0, 0, 0}, {10, 0, 0}, {10, 10, 0}}, 3.0f, {});
  EXPECT_FLOAT_EQ(p.speedAt(0.0f), 3.0f);
  EXPECT_FLOAT_EQ(p.speedAt(10.0f), 3.0f);  // the corner
  EXPECT_FLOAT_EQ(p.speedAt(20.0f), 3.0f);  // the end
}

TEST(PathSpeedProfile, StartsFromTheDronesSpeedSlowsForACornerAndStopsAtTheEnd) {
  const float a = 2.0f, cut = 0.5f;
  const PathSpeedProfile p({{0, 0, 0}, {20, 0, 0}, {20, 20, 0}}, 5.0f, {a, cut, 1.0f});
  EXPECT_FLOAT_EQ(p.speedAt(0.0f), 1.0f);
  EXPECT_NEAR(p.speedAt(2.0f), std::sqrt(1.0f + 2 * a * 2.0f), 1e-5f);
  EXPECT_FLOAT_EQ(p.speedAt(10.0f), 5.0f);  // cruising between
  // A right angle: the arc passing 0.5 m from the corner has radius cut sin45 / (1 - sin45).
  const float s45 = std::sqrt(0.5f);
  const float corner = std::sqrt(a * cut * s45 / (1 - s45));
  EXPECT_NEAR(PathSpeedProfile::cornerSpeed(0.0f, cut, a), corner, 1e-5f);
  EXPECT_NEAR(p.speedAt(20.0f), corner, 1e-5f);
  EXPECT_NEAR(p.speedAt(19.0f), std::sqrt(corner * corner + 2 * a), 1e-5f);  // braking for it
  EXPECT_FLOAT_EQ(p.speedAt(40.0f), 0.0f);
  EXPECT_TRUE(std::isinf(PathSpeedProfile::cornerSpeed(1.0f, cut, a)));  // straight on: no limit
}

TEST(PathSpeedProfile, WithALegTimeEachLegIsFlownInThatTime) {
  SpeedLimits legs;
  legs.leg_time_s = 0.5f;
  const PathSpeedProfile p({{0, 0, 0}, {2, 0, 0}, {2, 6, 0}}, 3.0f, legs);
  EXPECT_FLOAT_EQ(p.speedAt(1.0f), 4.0f);                                   // 2 m in 0.5 s
  EXPECT_FLOAT_EQ(p.speedAt(5.0f), 12.0f);                                  // 6 m in 0.5 s
  EXPECT_NEAR(p.advance(1.0f, 0.5f, 100.0f), 2.0f + 12.0f * 0.25f, 1e-5f);  // across the waypoint
  EXPECT_FLOAT_EQ(p.advance(7.0f, 1.0f, 8.0f), 8.0f);                       // never past the limit
}

TEST(LinearWaypointReference, WithALegTimeItReachesEachWaypointAfterThatTime) {
  SpeedLimits legs;
  legs.leg_time_s = 0.8f;
  LinearWaypointReference ref({0, 0, 0}, {{3, 0, 0}, {3, 5, 0}, {3, 5, 1}}, 6.0f, 100.0f, legs);
  for (int i = 0; i < 80; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.01f);
  EXPECT_NEAR(ref.progress(), 3.0f, 1e-4f);
  for (int i = 0; i < 40; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.01f);
  EXPECT_NEAR(ref.progress(), 5.5f, 1e-4f);  // half way along the 5 m leg
  std::vector<core::State> out(1);
  ref.sample(0.01f, 1, out.data());
  EXPECT_NEAR(out[0].velocity.y, 5.0f / 0.8f, 1e-4f);
  for (int i = 0; i < 80; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.01f);
  EXPECT_NEAR(ref.progress(), 8.5f, 1e-4f);  // the 1 m leg at 1.25 m/s, half done
}

TEST(LinearWaypointReference, WithAnAccelerationLimitItStartsFromRestAndComesToRestAtTheEnd) {
  LinearWaypointReference ref({0, 0, 0}, {{5, 0, 0}}, 4.0f, 100.0f, {2.0f, 0.25f, 0.0f});
  std::vector<core::State> out(10);
  ref.sample(0.1f, 10, out.data());
  EXPECT_NEAR(out[9].position.x, 1.0f, 0.1f);  // about a t^2 / 2 after 1 s
  EXPECT_NEAR(out[9].velocity.x, 2.0f, 0.2f);
  for (int i = 0; i < 100; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.01f);
  EXPECT_NEAR(ref.progress(), 1.0f, 0.05f);  // the same, advanced in control periods
  for (int i = 0; i < 1000; ++i) ref.advance(test::stateAt(ref.pointAt(ref.progress())), 0.01f);
  EXPECT_NEAR(ref.progress(), 5.0f, 1e-4f);
  ref.sample(0.1f, 3, out.data());
  EXPECT_FLOAT_EQ(out[2].velocity.x, 0.0f);
}

TEST(InputSmoother, KeepsAQuadraticAndDampsAlternatingInputs) {
  for (int m = 2; m <= 6; ++m) {
    float sum = 0.0f;
    for (int i = -m; i <= m; ++i) sum += InputSmoother::weight(m, i);
    EXPECT_NEAR(sum, 1.0f, 1e-5f) << m;
  }
  EXPECT_NEAR(InputSmoother::weight(2, 0), 17.0f / 35.0f, 1e-6f);  // the textbook 5-point window
  EXPECT_NEAR(InputSmoother::weight(2, 2), -3.0f / 35.0f, 1e-6f);
  // One nominal step per control period; the applied history continues the same quadratic.
  InputSmoother smoother(2, 0.01f, 0.01f);
  auto quadratic = [](int i) {
    const auto j = static_cast<float>(i);
    return core::Control{1.0f + 0.1f * j + 0.02f * j * j, {0.5f * j, 0, 0}};
  };
  for (int j = -2; j < 0; ++j) smoother.applied(quadratic(j));  // oldest first
  std::vector<core::Control> nominal;
  for (int j = 0; j < 8; ++j) nominal.push_back(quadratic(j));
  smoother.smooth(nominal);
  for (int j = 0; j < 6; ++j) {  // the last two windows run past the end (its last entry repeated)
    EXPECT_NEAR(nominal[j].thrust, quadratic(j).thrust, 1e-4f) << j;
    EXPECT_NEAR(nominal[j].body_rate.x, quadratic(j).body_rate.x, 1e-4f) << j;
  }
  InputSmoother chatter(2, 0.01f, 0.01f);
  std::vector<core::Control> alternating;
  for (int j = 0; j < 9; ++j) alternating.push_back({0.0f, {j % 2 ? 3.0f : -3.0f, 0, 0}});
  chatter.smooth(alternating);
  // The 5-point window passes 13/35 of an input that flips every step: +-3 rad/s to +-1.11.
  EXPECT_NEAR(std::fabs(alternating[4].body_rate.x), 3.0f * 13.0f / 35.0f, 1e-5f);
}

TEST(InputSmoother, OffLeavesTheNominalAsItIs) {
  InputSmoother off(0, 0.02f, 0.01f);
  std::vector<core::Control> nominal{{1.0f, {3.0f, 0, 0}}, {2.0f, {-3.0f, 0, 0}}, {3.0f, {3.0f, 0, 0}}};
  const auto before = nominal;
  off.applied({9.0f, {9.0f, 9.0f, 9.0f}});
  off.smooth(nominal);
  for (size_t j = 0; j < nominal.size(); ++j) {
    EXPECT_EQ(nominal[j].thrust, before[j].thrust);
    EXPECT_EQ(nominal[j].body_rate.x, before[j].body_rate.x);
  }
}

TEST(WaypointProgress, PassesOnlyInOrderWithinTheRadius) {
  core::WaypointProgress p({{0, 0, 0}, {5, 0, 0}, {0.3f, 0, 0}}, 0.5f);
  EXPECT_FALSE(p.update({0.3f, 0.0f, 0.0f}) && p.next() != 1);  // passes waypoint 0 only
  EXPECT_EQ(p.next(), 1);
  EXPECT_FALSE(p.update({0.3f, 0.0f, 0.0f}));  // near waypoint 2, but 1 comes first
  EXPECT_TRUE(p.update({5.2f, 0.2f, 0.0f}));
  EXPECT_TRUE(p.update({0.3f, 0.0f, 0.0f}));
  EXPECT_TRUE(p.complete());
  EXPECT_EQ(p.passed(), 3);
}

}  // namespace
}  // namespace mppi
