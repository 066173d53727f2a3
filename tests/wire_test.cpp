#include "proto/wire/wire.hpp"

#include <gtest/gtest.h>

#include "tests/support/test_factories.hpp"

namespace mppi::wire {
namespace {

// Every setting of the table has a proto field of its name and type, and survives the trip:
// a setting added to the table without its proto field (control_period_s was missing) fails here.
TEST(WireSettings, EverySettingHasItsProtoField) { EXPECT_EQ(settingsMissingFromProto(), std::vector<std::string>{}); }

TEST(WireSettings, EverySettingRoundTripsThroughTheProto) {
  core::MppiSettings changed;
  float v = 0.125f;
  for (const core::SettingSpec& spec : core::settingSpecs()) {
    v += 0.25f;
    switch (spec.kind) {
      case core::SettingKind::kInteger:
        *spec.integer(changed) += 3;
        break;
      case core::SettingKind::kReal:
        *spec.real(changed) = v;
        break;
      case core::SettingKind::kSeed:
        *spec.seed(changed) = 0xfedcba9876543210ull;
        break;
      case core::SettingKind::kDiagonal:
        *spec.diagonal(changed) = {v, {v + 1.0f, v + 2.0f, v + 3.0f}};
        break;
      case core::SettingKind::kChoice:  // the last choice (never the default's first)
        spec.set_choice(changed, static_cast<int>(spec.choices.size()) - 1);
        break;
    }
  }
  v1::ControllerSettings message;
  toProto(changed, &message);
  core::MppiSettings back;  // defaults, every one overwritten by the message
  applyProto(message, &back);
  for (const core::SettingSpec& spec : core::settingSpecs())
    EXPECT_EQ(core::formatSetting(back, spec), core::formatSetting(changed, spec)) << spec.name;
}

TEST(WireSettings, UnsetFieldsKeepTheDefaultsAndOnlyNamedSettingsAreWritten) {
  core::MppiSettings overrides;
  overrides.horizon_steps = 17;
  overrides.control_period_s = 0.02f;
  v1::ControllerSettings message;
  toProto(overrides, {"horizon_steps", "control_period_s"}, &message);
  EXPECT_TRUE(message.has_horizon_steps());
  EXPECT_TRUE(message.has_control_period_s());
  EXPECT_FALSE(message.has_rollouts());
  EXPECT_FALSE(message.has_noise_variance());
  core::MppiSettings resolved;
  resolved.rollouts = 99;
  applyProto(message, &resolved);
  EXPECT_EQ(resolved.horizon_steps, 17);
  EXPECT_FLOAT_EQ(resolved.control_period_s, 0.02f);
  EXPECT_EQ(resolved.rollouts, 99);
  EXPECT_THROW(toProto(overrides, {"no_such_setting"}, &message), std::invalid_argument);
  // An enum left UNSPECIFIED on purpose is refused by name, not taken as the default.
  message.set_reference(v1::REFERENCE_KIND_UNSPECIFIED);
  applyProto(message, &resolved);
  EXPECT_NE(core::validateSettings(resolved).find("settings.reference"), std::string::npos);
}

TEST(WireSettings, ADiagonalWithSomeEntriesKeepsTheOthers) {
  // Unset entries were read as 0: only the thrust given turned the body-rate noise off.
  v1::ControllerSettings message;
  message.mutable_noise_variance()->set_thrust(5.0);
  message.mutable_input_weight()->set_body_rate_z(0.0);  // an entry set to 0 on purpose is 0
  core::MppiSettings resolved;
  const core::MppiSettings defaults;
  applyProto(message, &resolved);
  EXPECT_FLOAT_EQ(resolved.noise_variance.thrust, 5.0f);
  EXPECT_FLOAT_EQ(resolved.noise_variance.body_rate.x, defaults.noise_variance.body_rate.x);
  EXPECT_FLOAT_EQ(resolved.noise_variance.body_rate.z, defaults.noise_variance.body_rate.z);
  EXPECT_FLOAT_EQ(resolved.costs.input.r.body_rate.z, 0.0f);
  EXPECT_FLOAT_EQ(resolved.costs.input.r.thrust, defaults.costs.input.r.thrust);
}

TEST(WireTypes, StateDroneModelObstacleAndCommandRoundTrip) {
  core::State x = test::stateAt({1.5f, -2.0f, 3.25f});
  x.orientation = core::normalized(core::Quat{0.9f, 0.1f, -0.2f, 0.3f});
  x.velocity = {0.5f, 0.25f, -1.0f};
  x.body_rate = {0.1f, 0.2f, 0.3f};
  const v1::DroneState msg = stateMessage(x, 42, 123456789);
  EXPECT_EQ(msg.sequence(), 42u);
  EXPECT_EQ(msg.stamp_ns(), 123456789);
  const core::State y = fromProto(msg);
  EXPECT_EQ(y.position.x, x.position.x);
  EXPECT_EQ(y.orientation.z, x.orientation.z);
  EXPECT_EQ(y.velocity.z, x.velocity.z);
  EXPECT_EQ(y.body_rate.y, x.body_rate.y);

  const core::DroneParameters p = *core::findDronePreset("mrs-x500");
  v1::DroneModel m;
  toProto(p, &m);
  const core::DroneParameters q = fromProto(m);
  EXPECT_EQ(q.name, p.name);
  EXPECT_EQ(q.mass_kg, p.mass_kg);
  EXPECT_EQ(q.inertia_kg_m2.z, p.inertia_kg_m2.z);
  EXPECT_EQ(q.body_rate_z_max_rad_s, p.body_rate_z_max_rad_s);
  m.set_gravity_m_s2(0.0);  // 0 on the wire: the default
  EXPECT_EQ(fromProto(m).gravity_m_s2, core::DroneParameters{}.gravity_m_s2);

  v1::SessionConfig config;
  addObstacle(core::Obstacle::cylinder(2.0f, 0.0f, 0.5f), &config);
  addObstacle(core::Obstacle::sphere({1.0f, 2.0f, 3.0f}, 0.25f), &config);
  addObstacle(core::Obstacle::box({-1.0f, -2.0f, 0.0f}, {1.0f, 2.0f, 5.0f}), &config);
  ASSERT_EQ(config.obstacles_size(), 1);
  ASSERT_EQ(config.sphere_obstacles_size(), 1);
  ASSERT_EQ(config.box_obstacles_size(), 1);
  v1::CylinderObstacle o = config.obstacles(0);
  EXPECT_EQ(o.z_min_m(), 0.0);  // unbounded in z
  EXPECT_EQ(o.z_max_m(), 0.0);
  EXPECT_EQ(fromProto(o).z_max, core::Obstacle{}.z_max);
  o.set_z_min_m(1.0);
  o.set_z_max_m(4.0);
  EXPECT_EQ(fromProto(o).z_min, 1.0f);
  const core::Obstacle sphere = fromProto(config.sphere_obstacles(0));
  EXPECT_EQ(sphere.shape, core::ObstacleShape::kSphere);
  EXPECT_EQ(sphere.center.z, 3.0f);
  EXPECT_EQ(sphere.radius, 0.25f);
  const core::Obstacle box = fromProto(config.box_obstacles(0));
  EXPECT_EQ(box.shape, core::ObstacleShape::kBox);
  EXPECT_EQ(box.center.z, 2.5f);
  EXPECT_EQ(box.half_size.y, 2.0f);
  EXPECT_EQ(config.box_obstacles(0).max_m().z(), 5.0);

  v1::Command c;
  setCommandControl({7.5f, {0.5f, -0.25f, 0.125f}}, &c);
  const core::Control u = commandControl(c);
  EXPECT_EQ(u.thrust, 7.5f);
  EXPECT_EQ(u.body_rate.y, -0.25f);
}

}  // namespace
}  // namespace mppi::wire
