#include "core/dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

using core::Control;
using core::State;
using core::Vec3;

TEST(Dynamics, HoverEquilibriumHolds) {
  const auto m = test::thesisModel();
  State x = test::stateAt({1.0f, 2.0f, 3.0f});
  for (int i = 0; i < 1000; ++i) x = core::step(m, x, core::hoverControl(m), 0.01f);
  EXPECT_NEAR(x.position.x, 1.0f, 1e-5f);
  EXPECT_NEAR(x.position.y, 2.0f, 1e-5f);
  EXPECT_NEAR(x.position.z, 3.0f, 1e-3f);  // 10 s of float round-off only
  EXPECT_NEAR(core::norm(x.velocity), 0.0f, 1e-3f);
  EXPECT_NEAR(core::norm(x.body_rate), 0.0f, 1e-6f);
}

TEST(Dynamics, FreeFallMatchesHalfGTSquared) {
  const auto m = test::thesisModel();  // T_min = 0, so zero thrust is feasible
  State x = test::stateAt({0.0f, 0.0f, 100.0f});
  const float dt = 0.01f;
  const int steps = 200;
  for (int i = 0; i < steps; ++i) x = core::step(m, x, Control{0.0f, {}}, dt);
  const float t = dt * steps;
  EXPECT_NEAR(x.position.z, 100.0f - 0.5f * m.gravity * t * t, 1e-3f);
  EXPECT_NEAR(x.velocity.z, -m.gravity * t, 1e-4f);
}

TEST(Dynamics, RotorClippingKeepsRotorsInLimitsAndThrustIsTheClippedSum) {
  const auto m = test::x500Model();
  State x = test::stateAt({});
  x.body_rate = {1.0f, -2.0f, 0.5f};
  const Control extreme[] = {{100.0f, {50.0f, -50.0f, 10.0f}}, {0.0f, {-30.0f, 0.0f, 0.0f}},
                             {m.hover_thrust, {3.0f, 3.0f, 0.1f}}, {40.0f, {0.0f, 0.0f, -5.0f}}};
  for (const auto& u : extreme) {
    const auto in = core::feasibleInput(m, x, u, 0.01f);
    float sum = 0.0f;
    for (float t : in.rotor) {
      EXPECT_GE(t, m.rotor_min);
      EXPECT_LE(t, m.rotor_max);
      sum += t;
    }
    EXPECT_NEAR(in.thrust, sum, 1e-4f);
  }
}

TEST(Dynamics, UnclippedInputReachesTheDesiredRateInOneStep) {
  // Eq. 2.14-2.19 without saturation: the reconstructed rate equals the desired rate.
  const auto m = test::thesisModel();
  State x = test::stateAt({});
  x.body_rate = {0.2f, -0.1f, 0.05f};
  const Control u{m.hover_thrust, {0.3f, -0.2f, 0.1f}};
  const auto in = core::feasibleInput(m, x, u, 0.01f);
  const Vec3 w = core::feasibleBodyRate(m, x, in, 0.01f);
  EXPECT_NEAR(w.x, 0.3f, 1e-4f);
  EXPECT_NEAR(w.y, -0.2f, 1e-4f);
  EXPECT_NEAR(w.z, 0.1f, 1e-4f);
  EXPECT_NEAR(in.thrust, m.hover_thrust, 1e-4f);
}

TEST(Dynamics, QuaternionStaysUnitOver10kSteps) {
  const auto m = test::thesisModel();
  State x = test::stateAt({});
  for (int i = 0; i < 10000; ++i) {
    const float s = static_cast<float>(i) * 0.01f;
    x = core::step(m, x, Control{m.hover_thrust, {2.0f * std::sin(s), 1.5f * std::cos(0.7f * s), 0.2f}}, 0.01f);
    ASSERT_NEAR(std::sqrt(core::dot(x.orientation, x.orientation)), 1.0f, 1e-5f) << "step " << i;
  }
}

TEST(Dynamics, Rk4MatchesAnalyticConstantRateRotation) {
  // Torque-free spin about z (a principal axis) keeps omega constant: q(t) = (cos(wt/2), 0, 0, sin(wt/2)).
  const auto m = test::thesisModel();
  State x = test::stateAt({});
  const float w = 2.0f;
  x.body_rate = {0.0f, 0.0f, w};
  const float dt = 0.01f;
  for (int i = 0; i < 100; ++i) x = core::rk4Step(m, x, m.hover_thrust, Vec3{}, dt);
  const float t = 100 * dt;
  EXPECT_NEAR(x.orientation.w, std::cos(0.5f * w * t), 1e-5f);
  EXPECT_NEAR(x.orientation.z, std::sin(0.5f * w * t), 1e-5f);
  EXPECT_NEAR(x.orientation.x, 0.0f, 1e-6f);
  EXPECT_NEAR(x.body_rate.z, w, 1e-6f);
}

TEST(Dynamics, AllocationInverseIsExact) {
  const auto m = test::thesisModel();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      float v = 0.0f;
      for (int k = 0; k < 4; ++k) v += m.allocation[r][k] * m.inv_allocation[k][c];
      EXPECT_NEAR(v, r == c ? 1.0f : 0.0f, 1e-5f);
    }
}

TEST(Dynamics, PositivePitchRateTiltsThrustTowardsPlusX) {
  // Frame convention check (FLU body, ENU world): +omega_y pitches the thrust axis towards +x.
  const auto m = test::thesisModel();
  State x = test::stateAt({});
  for (int i = 0; i < 10; ++i) x = core::step(m, x, Control{m.hover_thrust, {0.0f, 1.0f, 0.0f}}, 0.01f);
  EXPECT_GT(core::bodyZAxis(x.orientation).x, 0.05f);
}

TEST(DronePresets, ValidateAndReportTheOffendingField) {
  for (const auto& p : core::dronePresets()) EXPECT_EQ(core::validateDroneParameters(p), "") << p.name;
  auto p = *core::findDronePreset("thesis-sim");
  p.mass_kg = -1.0f;
  EXPECT_NE(core::validateDroneParameters(p).find("mass_kg"), std::string::npos);
  p = *core::findDronePreset("thesis-sim");
  p.rotor_thrust_max_n = 1.0f;
  EXPECT_NE(core::validateDroneParameters(p).find("rotor_thrust_max_n"), std::string::npos);
}

TEST(DronePresets, X500ThrottleMapHitsTheMeasuredHoverThrottle) {
  const auto p = *core::findDronePreset("mrs-x500");
  EXPECT_NEAR(core::thrustToThrottle(p, p.mass_kg * p.gravity_m_s2), 0.4654f, 2e-3f);
}

}  // namespace
}  // namespace mppi
