#include "server/mppi/linear_waypoint_reference.hpp"

#include <gtest/gtest.h>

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
