// The realistic plant against the reference figures of the MRS x500
// (../shared/reference/mrs-x500-model.md): rate-step responses (t63, t90, overshoot, 2 % settling)
// at 250 and 100 Hz, the spin-up loss, hover at the stated throttle; and the airframe file's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "core/drone_model.hpp"
#include "core/text_file.hpp"
#include "sim_client/airframe.hpp"
#include "sim_client/realistic_plant.hpp"

namespace mppi::sim {
namespace {

Airframe x500() { return loadAirframe(std::string(MPPI_SOURCE_DIR) + "/data/airframes/mrs-x500.json"); }

struct StepResponse {
  double t63 = -1, t90 = -1, overshoot = 0, settling = 0;
};

/// Hover for 1 s at hover thrust, then step the rate command on one axis (0 roll, 2 yaw); the
/// plant integrates at `rate_hz` and the response is read at every plant step.
StepResponse rateStep(int axis, float rate, float rate_hz, double window_s = 1.0) {
  Airframe a = x500();
  a.plant_rate_hz = rate_hz;
  const float h = 1.0f / rate_hz;
  core::State start;
  start.position = {0, 0, 100};
  RealisticPlant plant(a, start);
  const float hover = a.mass_kg * a.gravity_m_s2;
  core::Control cmd{hover, {}};
  for (int i = 0; i < static_cast<int>(rate_hz); ++i) plant.step(cmd, h);
  float* target = axis == 0 ? &cmd.body_rate.x : &cmd.body_rate.z;
  *target = rate;
  StepResponse r;
  double peak = 0.0;
  const int n = static_cast<int>(window_s * rate_hz);
  for (int i = 1; i <= n; ++i) {
    plant.step(cmd, h);
    const core::Vec3 w = plant.state().body_rate;
    const double y = (axis == 0 ? w.x : w.z) / rate;
    const double t = static_cast<double>(i) * h;
    if (r.t63 < 0 && y >= 0.632) r.t63 = t;
    if (r.t90 < 0 && y >= 0.9) r.t90 = t;
    peak = std::max(peak, y);
    if (std::fabs(y - 1.0) > 0.02) r.settling = t;
  }
  r.overshoot = std::max(0.0, peak - 1.0);
  return r;
}

// The reference's table, and how close the plant must come. The plant's rate gains were identified
// from the 250 Hz roll 1 rad/s and yaw 0.1 rad/s rows (the MRS controller's own gains act on its
// mixer's normalised units, ours on torque: docs/realistic-plant.md); the other rows are not fitted.
struct ReferenceRow {
  const char* name;
  int axis;
  float rate, hz;
  double t63, t90, overshoot, settling;
};
constexpr ReferenceRow kRows[] = {
    {"250 Hz roll 1 rad/s", 0, 1.0f, 250.0f, 0.044, 0.068, 0.085, 0.176},
    {"250 Hz roll 3 rad/s", 0, 3.0f, 250.0f, 0.052, 0.076, 0.077, 0.184},
    {"250 Hz yaw 0.1 rad/s", 2, 0.1f, 250.0f, 0.136, 0.264, 0.0, 0.42},
    {"100 Hz roll 1 rad/s", 0, 1.0f, 100.0f, 0.05, 0.06, 0.16, 0.23},
    {"100 Hz yaw 1 rad/s", 2, 1.0f, 100.0f, 0.14, 0.25, 0.0, 0.39},
};

TEST(RealisticPlant, RateStepsMatchTheReferenceTable) {
  // Tolerances: t63 and t90 within 20 % (at 100 Hz one plant step is 10 ms, a fifth of t63),
  // overshoot within 5 percentage points, 2 % settling within 40 % (it is where a slow tail last
  // crosses a 2 % band, the least robust of the four).
  for (const ReferenceRow& row : kRows) {
    SCOPED_TRACE(row.name);
    const StepResponse r = rateStep(row.axis, row.rate, row.hz);
    std::printf("%-22s t63 %.3f s  t90 %.3f s  overshoot %4.1f %%  settling %.3f s\n", row.name, r.t63, r.t90,
                100.0 * r.overshoot, r.settling);
    EXPECT_NEAR(r.t63, row.t63, 0.2 * row.t63);
    EXPECT_NEAR(r.t90, row.t90, 0.2 * row.t90);
    EXPECT_NEAR(r.overshoot, row.overshoot, 0.05);
    EXPECT_NEAR(r.settling, row.settling, 0.4 * row.settling);
  }
}

// The session model derived from a shipped airframe file against its preset: the thesis drone's
// file is its preset; the x500's plant has the reference data's yaw coefficient, not Table 5.6's
// (the model error the realistic plant flies with), so a model derived from it is another drone
// and may not borrow the preset's name (and primitives) - nor may one with 1 % more mass.
TEST(RealisticPlant, AModelDerivedFromAnAirframeFileIsItsPresetOnlyWhereTheirDynamicsAgree) {
  auto derived = [](const std::string& name) {
    return controllerModel(loadAirframe(std::string(MPPI_SOURCE_DIR) + "/data/airframes/" + name + ".json"));
  };
  const core::DroneParameters thesis = derived("thesis-sim");
  EXPECT_EQ(core::droneDifference(thesis, *core::findDronePreset("thesis-sim")), "");
  EXPECT_EQ(core::droneDifference(derived("mrs-x500"), *core::findDronePreset("mrs-x500")),
            "torque_constant_m 0.031500 against 0.070000");
  core::DroneParameters heavier = thesis;
  heavier.mass_kg *= 1.01f;
  EXPECT_EQ(core::droneDifference(heavier, *core::findDronePreset("thesis-sim")).rfind("mass_kg ", 0), 0u);
}

TEST(RealisticPlant, HoversAtTheStatedThrottle) {
  const Airframe a = x500();
  core::State start;
  start.position = {0, 0, 100};
  RealisticPlant plant(a, start);
  const float hover = a.mass_kg * a.gravity_m_s2;
  EXPECT_NEAR(plant.throttleFor(hover), 0.4654, 5e-4);                // the reference's hover throttle
  EXPECT_NEAR(controllerModel(a).throttle.sqrt_gain, 0.28980, 5e-4);  // its throttle map
  EXPECT_NEAR(controllerModel(a).throttle.offset, -0.17647, 5e-4);
  for (int i = 0; i < 500; ++i) plant.step({hover, {}}, 0.01f);  // 5 s
  EXPECT_NEAR(plant.state().position.z, 100.0f, 1e-3f);
  EXPECT_NEAR(plant.state().velocity.z, 0.0f, 1e-3f);
  for (float u : plant.motorCommands()) EXPECT_NEAR(u, 0.4654f, 5e-4f);
}

TEST(RealisticPlant, SpinUpFromRestLosesTheReferenceHeight) {
  // From 0 rpm at hover throttle the x500 loses 0.44 m in the first second (vz -0.456 m/s).
  const Airframe a = x500();
  core::State start;
  start.position = {0, 0, 100};
  RealisticPlant plant(a, start, /*spun_up=*/false);
  for (int i = 0; i < 100; ++i) plant.step({a.mass_kg * a.gravity_m_s2, {}}, 0.01f);
  EXPECT_NEAR(100.0f - plant.state().position.z, 0.44f, 0.03f);
  EXPECT_NEAR(plant.state().velocity.z, -0.456f, 0.03f);
}

TEST(RealisticPlant, DragAndWindPushTheDrone) {
  // In a 5 m/s wind with the thrust of hover, the drone drifts downwind and tends towards the
  // air's speed (quadratic drag: v' = c |w - v| (w - v) / m).
  const Airframe a = x500();
  core::State start;
  start.position = {0, 0, 100};
  RealisticPlant plant(a, start, true, [](double) { return core::Vec3{5.0f, 0.0f, 0.0f}; });
  for (int i = 0; i < 100; ++i) plant.step({a.mass_kg * a.gravity_m_s2, {}}, 0.01f);
  const double expected_v = 5.0 - 1.0 / (1.0 / 5.0 + a.drag_coefficient / a.mass_kg * 1.0);  // exact for 1 s
  EXPECT_NEAR(plant.state().velocity.x, expected_v, 0.02);
  EXPECT_GT(plant.state().position.x, 0.1f);
}

TEST(RealisticPlant, SaturatedMotorsKeepThrustOverAttitude) {
  // Full thrust and a large roll rate: the mixer scales the roll torque, not the collective.
  const Airframe a = x500();
  core::State start;
  start.position = {0, 0, 100};
  RealisticPlant plant(a, start);
  plant.step({4.0f * a.rotorThrustMax(), {3.0f, 0.0f, 0.0f}}, 0.004f);
  for (float u : plant.motorCommands()) {
    EXPECT_GE(u, 0.0f);
    EXPECT_LE(u, 1.0f);
  }
  float sum = 0.0f;
  for (float u : plant.motorCommands()) sum += u;
  EXPECT_GT(sum / 4.0f, 0.9f);  // the collective stays near full
}

TEST(Airframe, FileErrorsNameTheField) {
  auto error = [](const std::string& text) {
    try {
      airframeFromJson(text, "test.json");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("{").find("not JSON"), std::string::npos);
  EXPECT_NE(error("[]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(error("{\"name\": \"x\"}").find("\"mass_kg\" is missing"), std::string::npos);
  // A valid file with one field broken at a time.
  std::string good = core::readTextFile(std::string(MPPI_SOURCE_DIR) + "/data/airframes/mrs-x500.json", "airframe");
  auto with = [&good](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_EQ(error(good), "no error");
  EXPECT_NE(error(with("\"rpm_max\": 7800", "\"rpm_max\": 100")).find("rpm_min and rpm_max"), std::string::npos);
  EXPECT_NE(error(with("\"mass_kg\": 2.0", "\"mass_kg\": 200.0")).find("cannot lift"), std::string::npos);
  EXPECT_NE(error(with("\"rate_kp\": [29.27, 29.27, 7.84]", "\"rate_kp\": [1, 2]")).find("rate_kp"), std::string::npos);
  EXPECT_NE(
      error(with("\"motor_time_constant_s\": 0.03", "\"motor_time_constant_s\": -1")).find("motor_time_constant_s"),
      std::string::npos);
  EXPECT_NE(error(with("\"yaw\":   [-1, -1, 1, 1]", "\"yaw\":   [0, 0, 0, 0]")).find("allocation"), std::string::npos);
}

}  // namespace
}  // namespace mppi::sim
