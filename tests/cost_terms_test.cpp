#include <gtest/gtest.h>

#include <cmath>

#include "core/input_cost.hpp"
#include "core/obstacle_cost.hpp"
#include "core/tracking_cost.hpp"
#include "core/waypoint_cost.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

using core::Quat;

TEST(QuaternionDistance, ZeroForSameRotationIncludingNegatedQuaternion) {
  const Quat q = core::normalized(Quat{0.3f, -0.5f, 0.7f, 0.1f});
  EXPECT_NEAR(core::quaternionDistance(q, q), 0.0f, 1e-6f);
  EXPECT_NEAR(core::quaternionDistance(q, -1.0f * q), 0.0f, 1e-6f);  // Eq. 4.7: d_q(q, -q) = 0
}

TEST(QuaternionDistance, OneAtHalfTurnAndMonotoneBefore) {
  float last = -1.0f;
  for (int deg = 0; deg <= 180; deg += 10) {
    const float d = core::quaternionDistance(Quat{}, core::yawQuat(static_cast<float>(deg) * 3.14159265f / 180.0f));
    EXPECT_GT(d, last);
    last = d;
  }
  EXPECT_NEAR(last, 1.0f, 1e-6f);
}

TEST(InputCost, MinimalAtHoverWithoutChange) {
  const core::InputCostWeights w;
  const float hover = 8.0f;
  const core::Control u_hover{hover, {}};
  EXPECT_FLOAT_EQ(core::inputCost(w, u_hover, u_hover, hover), 0.0f);
  const core::Control u_rate{hover, {1.0f, 0.0f, 0.0f}};
  EXPECT_NEAR(core::inputCost(w, u_rate, u_rate, hover), w.r.body_rate.x, 1e-6f);
  EXPECT_NEAR(core::inputCost(w, u_rate, u_hover, hover), w.r.body_rate.x + w.r_delta.body_rate.x, 1e-6f);
}

TEST(TrackingCost, ZeroOnTheReferenceAndWeightedOffIt) {
  const core::TrackingWeights w;
  core::State ref = test::stateAt({1.0f, 2.0f, 3.0f});
  EXPECT_FLOAT_EQ(core::trackingCost(w, ref, ref), 0.0f);
  core::State x = ref;
  x.position.x += 0.5f;
  x.velocity.y = 2.0f;
  EXPECT_NEAR(core::trackingCost(w, x, ref), w.position * 0.25f + w.velocity * 4.0f, 1e-4f);
}

TEST(WaypointReward, NeighbourhoodIsABallOfRadiusDw) {
  const core::WaypointReward w;  // d_w = 0.5
  EXPECT_TRUE(core::inWaypointNeighbourhood(w, {0.0f, 0.0f, 0.49f}, {}));
  EXPECT_FALSE(core::inWaypointNeighbourhood(w, {0.0f, 0.36f, 0.36f}, {}));
}

TEST(ObstacleCost, VerticalCylinderIndicatorCountsOverlapsOnce) {
  const core::ObstacleCostParams params;
  core::Cylinder a;
  a.center_x = 1.0f;
  a.radius = 0.5f;
  a.z_min = 0.0f;
  a.z_max = 5.0f;
  core::Cylinder b = a;  // same place: the indicator of Eq. 5.1 is still 1
  const core::Cylinder obstacles[] = {a, b};
  EXPECT_FLOAT_EQ(core::obstacleCost(params, obstacles, 2, {1.2f, 0.2f, 2.0f}), params.collision_cost);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, obstacles, 2, {1.2f, 0.2f, 5.5f}), 0.0f);  // above
  EXPECT_FLOAT_EQ(core::obstacleCost(params, obstacles, 2, {1.6f, 0.0f, 2.0f}), 0.0f);  // beside
  core::ObstacleCostParams padded = params;
  padded.clearance_m = 0.2f;
  EXPECT_FLOAT_EQ(core::obstacleCost(padded, obstacles, 2, {1.6f, 0.0f, 2.0f}), params.collision_cost);
}

}  // namespace
}  // namespace mppi
