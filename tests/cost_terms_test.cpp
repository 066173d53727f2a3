#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/input_cost.hpp"
#include "core/obstacle_cost.hpp"
#include "core/rollout.hpp"
#include "core/start_state_cost.hpp"
#include "core/tracking_cost.hpp"
#include "core/waypoint_cost.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

using core::Quat;

/// One noise-free rollout (K = 1) of `nominal` from `start`, against `reference` (one state a step).
core::RolloutProblem singleRollout(const core::DroneModel& model, core::Vec3 start,
                                   const std::vector<core::Control>& nominal,
                                   const std::vector<core::State>& reference) {
  core::RolloutProblem p;
  p.model = model;
  p.initial_state = test::stateAt(start);
  p.previous_control = core::hoverControl(model);
  p.nominal = nominal.data();
  p.reference = reference.data();
  p.horizon_steps = static_cast<int>(nominal.size());
  p.rollouts = 1;
  return p;
}

// Eq. 4.9 by hand: three states, the middle one nearest in 3D to the target's position; the term
// is rho_pi of that state, whatever the other states' (larger or smaller) rho_pi are.
TEST(StartStateTerm, IsRhoPiAtTheStateNearestInPositionByHand) {
  core::TrackingWeights w{800.0f, 5.0f, 5.0f, 5.0f};
  core::State target = test::stateAt({2.0f, 0.0f, 1.0f});
  target.velocity = {3.0f, 0.0f, 0.0f};
  core::State a = test::stateAt({0.0f, 0.0f, 1.0f});  // 2 m away, but at the target's velocity
  a.velocity = target.velocity;
  core::State b = test::stateAt({1.9f, 0.0f, 1.0f});  // 0.1 m away, at rest
  core::State c = test::stateAt({3.0f, 0.0f, 1.0f});  // 1 m away
  core::NearestStartState nearest;
  for (const auto& x : {a, b, c}) nearest.visit(w, x, target);
  // rho_pi(b, target) = 800 * 0.1^2 + 5 * |0 - 3|^2 (same attitude, no rates) = 8 + 45
  EXPECT_NEAR(nearest.term, 53.0f, 1e-3f);
  EXPECT_NEAR(nearest.best_d2, 0.01f, 1e-6f);
  core::NearestStartState tie;  // equal distances: the earlier state counts
  tie.visit(w, a, target);
  tie.visit(w, test::stateAt({4.0f, 0.0f, 1.0f}), target);
  EXPECT_NEAR(tie.term, 800.0f * 4.0f, 1e-2f);
}

// The rollout adds exactly the Eq. 4.9 term of its own states, and nothing without a target.
TEST(StartStateTerm, RolloutAddsTheTermOfItsNearestStateOnlyWithATarget) {
  const auto model = test::thesisModel();
  const int n = 30;
  std::vector<core::Control> nominal(n, core::Control{model.hover_thrust + 2.0f, {0.0f, 0.5f, 0.0f}});
  std::vector<core::State> reference(n, test::stateAt({0.0f, 0.0f, 1.0f}));
  core::RolloutProblem p = singleRollout(model, {0.0f, 0.0f, 1.0f}, nominal, reference);
  const float without = core::rollout(p, 0, nullptr);
  p.start_target.active = true;
  p.start_target.state = test::stateAt({0.05f, 0.0f, 1.1f});
  p.start_target.state.velocity = {0.5f, 0.0f, 0.5f};
  const float with = core::rollout(p, 0, nullptr);
  core::NearestStartState expected;  // the same states, rolled out by hand
  core::State x = p.initial_state;
  expected.visit(p.weights.primitive, x, p.start_target.state);
  for (int j = 0; j < n; ++j) {
    x = core::step(model, x, core::clampToLimits(model, nominal[j]), p.dt);
    expected.visit(p.weights.primitive, x, p.start_target.state);
  }
  EXPECT_GT(expected.term, 0.0f);
  EXPECT_NEAR(with - without, expected.term, 1e-3f * (1.0f + expected.term));
}

/// The split GPU rollout's order of work on the CPU: every input first, then every state, then
/// the costs over the stored states (core::detail::RolloutCost, as the costing warp runs it).
struct StatesThenCosts {
  const core::RolloutProblem& p;
  std::uint32_t k;
  template <bool kStartTarget, bool kApproach, bool kObstacles>
  float run() const {
    std::vector<core::Control> u(p.horizon_steps);
    for (int j = 0; j < p.horizon_steps; ++j) u[j] = core::perturbedControl(p, k, j);
    std::vector<core::State> x(p.horizon_steps);
    core::State state = p.initial_state;
    for (int j = 0; j < p.horizon_steps; ++j) x[j] = state = core::step(p.model, state, u[j], p.dt);
    core::detail::RolloutCost<kStartTarget, kApproach, kObstacles> cost(p);
    for (int j = 0; j < p.horizon_steps; ++j) cost.add(p, j, u[j], x[j]);
    return cost.total(p);
  }
};

// Split rollouts (docs/gpu.md, "Split rollouts": the GPU kernel of small batches, on this seam) reorder the
// work, not the arithmetic: states computed first and costed afterwards give core::rollout's cost
// bit for bit, with every combination of the optional terms (start target, c_p^w, obstacles).
TEST(RolloutCost, StatesFirstThenCostsIsTheOneThreadRolloutBitForBit) {
  const auto model = test::thesisModel();
  const int n = 25;
  std::vector<core::Control> nominal;
  std::vector<core::State> reference;
  for (int j = 0; j < n; ++j) {
    nominal.push_back({model.hover_thrust + 0.3f * static_cast<float>(j % 5), {0.4f, -0.2f, 0.05f}});
    reference.push_back(test::stateAt({0.1f * static_cast<float>(j), 0.0f, 1.0f}));
  }
  core::RolloutProblem p = singleRollout(model, {0.0f, 0.0f, 1.0f}, nominal, reference);
  p.noise_std = {2.0f, {1.87f, 1.87f, 1.22f}};
  p.noise_key = core::noiseKey(7, 3);
  const std::vector<core::Vec3> waypoints{{0.3f, 0.0f, 1.0f}, {1.0f, 0.2f, 1.0f}};
  const std::vector<core::Obstacle> obstacles{core::Obstacle::sphere({0.5f, 0.1f, 1.0f}, 0.3f),
                                              core::Obstacle::cylinder(1.5f, 0.0f, 0.2f)};
  p.waypoints = waypoints.data();
  p.waypoint_count = 2;
  for (const bool target : {false, true})
    for (const float approach : {0.0f, 100.0f})
      for (const int obstacle_count : {0, 2}) {
        p.start_target.active = target;
        p.start_target.state = test::stateAt({0.6f, 0.1f, 1.1f});
        p.weights.waypoint.distance_weight = approach;
        p.obstacles = obstacles.data();
        p.obstacle_count = obstacle_count;
        for (std::uint32_t k = 0; k < 16; ++k)
          EXPECT_EQ(core::withCostTerms(p, StatesThenCosts{p, k}), core::rollout(p, k, nullptr))
              << "target " << target << " approach " << approach << " obstacles " << obstacle_count << " k " << k;
      }
}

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

// The lag shares weigh only the part of the position error along the reference's velocity,
// one ahead of the sample and one behind it.
TEST(TrackingCost, LagSharesWeighTheAlongTrackErrorOnly) {
  core::TrackingWeights w{100.0f, 0.0f, 0.0f, 0.0f, 0.25f, 0.5f};
  core::State ref = test::stateAt({0.0f, 0.0f, 1.0f});
  ref.velocity = {0.0f, 4.0f, 0.0f};
  core::State x = ref;
  x.position = {0.0f, 2.0f, 1.0f};  // 2 m ahead along the path
  EXPECT_NEAR(core::trackingCost(w, x, ref), 100.0f * 0.25f * 4.0f, 1e-3f);
  x.position = {0.0f, -2.0f, 1.0f};  // 2 m behind
  EXPECT_NEAR(core::trackingCost(w, x, ref), 100.0f * 0.5f * 4.0f, 1e-3f);
  x.position = {2.0f, 0.0f, 1.0f};  // 2 m beside the path: in full
  EXPECT_NEAR(core::trackingCost(w, x, ref), 100.0f * 4.0f, 1e-3f);
  x.position = {1.0f, 1.0f, 1.0f};  // 1 m beside and 1 m ahead
  EXPECT_NEAR(core::trackingCost(w, x, ref), 100.0f * (1.0f + 0.25f), 1e-3f);
  ref.velocity = {};  // a reference at rest has no direction: in full
  x.position = {0.0f, 2.0f, 1.0f};
  EXPECT_NEAR(core::trackingCost(w, x, ref), 100.0f * 4.0f, 1e-3f);
  w.lag_share_ahead = w.lag_share_behind = 1.0f;  // Eq. 4.4 as the thesis has it
  ref.velocity = {0.0f, 4.0f, 0.0f};
  x.velocity = ref.velocity;
  EXPECT_NEAR(core::trackingCost(w, x, ref), 100.0f * 4.0f, 1e-3f);
}

// Eq. 4.9's target is a place: its nearest state's offset counts in full whatever the lag shares.
TEST(StartStateTerm, IgnoresTheLagShares) {
  core::TrackingWeights w{100.0f, 0.0f, 0.0f, 0.0f, 0.1f, 0.1f};
  core::State target = test::stateAt({0.0f, 0.0f, 1.0f});
  target.velocity = {5.0f, 0.0f, 0.0f};
  core::State x = test::stateAt({0.5f, 0.0f, 1.0f});
  x.velocity = target.velocity;
  core::NearestStartState nearest;
  nearest.visit(w, x, target);
  EXPECT_NEAR(nearest.term, 100.0f * 0.25f, 1e-3f);
}

TEST(WaypointReward, NeighbourhoodIsABallOfRadiusDw) {
  const core::WaypointReward w;  // d_w = 0.5
  EXPECT_TRUE(core::inWaypointNeighbourhood(w, {0.0f, 0.0f, 0.49f}, {}));
  EXPECT_FALSE(core::inWaypointNeighbourhood(w, {0.0f, 0.36f, 0.36f}, {}));
}

TEST(ObstacleCost, VerticalCylinderIndicatorCountsOverlapsOnce) {
  const core::ObstacleCostParams params{10000.0f, 0.0f};  // exact shapes, no clearance
  const core::Obstacle a = core::Obstacle::cylinder(1.0f, 0.0f, 0.5f, 0.0f, 5.0f);
  const core::Obstacle b = a;  // same place: the indicator of Eq. 5.1 is still 1
  const core::Obstacle obstacles[] = {a, b};
  EXPECT_FLOAT_EQ(core::obstacleCost(params, obstacles, 2, {1.2f, 0.2f, 2.0f}), params.collision_cost);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, obstacles, 2, {1.2f, 0.2f, 5.5f}), 0.0f);  // above
  EXPECT_FLOAT_EQ(core::obstacleCost(params, obstacles, 2, {1.6f, 0.0f, 2.0f}), 0.0f);  // beside
  core::ObstacleCostParams padded = params;
  padded.clearance_m = 0.2f;
  EXPECT_FLOAT_EQ(core::obstacleCost(padded, obstacles, 2, {1.6f, 0.0f, 2.0f}), params.collision_cost);
}

TEST(ObstacleCost, SphereIsABallAroundItsCentre) {
  const core::ObstacleCostParams params{10000.0f, 0.0f};  // exact shapes, no clearance
  const core::Obstacle s = core::Obstacle::sphere({1.0f, 2.0f, 3.0f}, 0.5f);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &s, 1, {1.0f, 2.0f, 3.49f}), params.collision_cost);
  // Inside the cylinder a sphere's outline would give (horizontal distance 0), outside the ball.
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &s, 1, {1.0f, 2.0f, 3.51f}), 0.0f);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &s, 1, {1.3f, 2.3f, 3.3f}), 0.0f);  // 0.52 m away
  core::ObstacleCostParams padded = params;
  padded.clearance_m = 0.05f;
  EXPECT_FLOAT_EQ(core::obstacleCost(padded, &s, 1, {1.3f, 2.3f, 3.3f}), params.collision_cost);
}

TEST(ObstacleCost, BoxIsAxisAlignedBetweenItsCorners) {
  const core::ObstacleCostParams params{10000.0f, 0.0f};  // exact shapes, no clearance
  const core::Obstacle b = core::Obstacle::box({0.0f, 0.0f, 0.0f}, {2.0f, 1.0f, 4.0f});
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &b, 1, {1.9f, 0.9f, 3.9f}), params.collision_cost);  // corner
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &b, 1, {2.1f, 0.5f, 2.0f}), 0.0f);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &b, 1, {1.0f, 1.1f, 2.0f}), 0.0f);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, &b, 1, {1.0f, 0.5f, 4.1f}), 0.0f);
  core::ObstacleCostParams padded = params;
  padded.clearance_m = 0.2f;
  EXPECT_FLOAT_EQ(core::obstacleCost(padded, &b, 1, {2.1f, 0.5f, 2.0f}), params.collision_cost);
}

TEST(ObstacleCost, MixedShapesEachUseTheirOwnTest) {
  const core::ObstacleCostParams params{10000.0f, 0.0f};  // exact shapes, no clearance
  // A point inside the box's extent but far from the cylinder's axis and the sphere's centre.
  const core::Obstacle shapes[] = {core::Obstacle::cylinder(10.0f, 10.0f, 0.5f),
                                   core::Obstacle::sphere({-10.0f, 0.0f, 0.0f}, 0.5f),
                                   core::Obstacle::box({0.0f, 0.0f, 0.0f}, {1.0f, 1.0f, 1.0f})};
  EXPECT_FLOAT_EQ(core::obstacleCost(params, shapes, 3, {0.5f, 0.5f, 0.5f}), params.collision_cost);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, shapes, 2, {0.5f, 0.5f, 0.5f}), 0.0f);
  EXPECT_FLOAT_EQ(core::obstacleCost(params, shapes, 3, {10.2f, 10.2f, -50.0f}), params.collision_cost);
}

}  // namespace
}  // namespace mppi

namespace mppi {
namespace {

// c_p^w (thesis 5.3) by hand: a rollout pays c_p^w times its closest approach to the next
// waypoint over j = 0..N, the measured state included; only the next waypoint counts, and 0 turns
// it off.
TEST(WaypointApproach, AddsTheClosestDistanceToTheNextWaypointTimesItsWeight) {
  const auto model = test::thesisModel();
  const int n = 20;
  std::vector<core::Control> nominal(n, core::Control{model.hover_thrust + 1.0f, {0.0f, 0.0f, 0.0f}});
  std::vector<core::State> reference(n, test::stateAt({0.0f, 0.0f, 1.0f}));
  // Far enough that Eq. 4.8's reward is never earned; the second waypoint is nearer than the first.
  const std::vector<core::Vec3> waypoints = {{3.0f, 4.0f, 1.0f}, {0.0f, 0.0f, 1.2f}};
  core::RolloutProblem p = singleRollout(model, {0.0f, 0.0f, 1.0f}, nominal, reference);
  p.waypoints = waypoints.data();
  p.waypoint_count = 2;
  const float without = core::rollout(p, 0, nullptr);
  p.weights.waypoint.distance_weight = 100.0f;
  const float with = core::rollout(p, 0, nullptr);
  // The same states by hand: the drone climbs straight up from (0, 0, 1).
  float closest = core::norm(p.initial_state.position - waypoints[0]);
  core::State x = p.initial_state;
  for (int j = 0; j < n; ++j) {
    x = core::step(model, x, core::perturbedControl(p, 0, j), p.dt);
    closest = std::fmin(closest, core::norm(x.position - waypoints[0]));
  }
  EXPECT_NEAR(closest, 5.0f, 1e-3f);  // straight up, the horizontal 5 m dominate (sqrt(3^2 + 4^2))
  EXPECT_NEAR(with - without, 100.0f * closest, 1e-2f);
}

}  // namespace
}  // namespace mppi
