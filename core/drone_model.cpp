#include "core/drone_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace mppi::core {
namespace {

DroneParameters thesisSimDrone() {  // Table 5.1
  DroneParameters p;
  p.name = "thesis-sim";
  p.mass_kg = 0.85f;
  p.arm_length_m = 0.15f;
  p.torque_constant_m = 0.05f;
  p.inertia_kg_m2 = {0.001f, 0.001f, 0.0017f};
  p.rotor_thrust_min_n = 0.0f;
  p.rotor_thrust_max_n = 6.88f;
  p.body_rate_xy_max_rad_s = 15.0f;
  p.body_rate_z_max_rad_s = 0.3f;
  return p;
}

DroneParameters mrsX500Drone() {  // Table 5.6; throttle curve from the MRS simulator's x500
  DroneParameters p;
  p.name = "mrs-x500";
  p.mass_kg = 2.0f;
  p.arm_length_m = 0.25f;
  p.torque_constant_m = 0.07f;
  p.inertia_kg_m2 = {0.033f, 0.033f, 0.063f};
  p.rotor_thrust_min_n = 0.371f;
  p.rotor_thrust_max_n = 16.48f;
  p.body_rate_xy_max_rad_s = 3.0f;
  p.body_rate_z_max_rad_s = 0.1f;
  p.throttle = {0.28980f, -0.17647f};
  return p;
}

}  // namespace

std::string droneDifference(const DroneParameters& a, const DroneParameters& b) {
  const struct {
    const char* field;
    float a, b;
  } fields[] = {{"mass_kg", a.mass_kg, b.mass_kg},
                {"arm_length_m", a.arm_length_m, b.arm_length_m},
                {"torque_constant_m", a.torque_constant_m, b.torque_constant_m},
                {"inertia_kg_m2.x", a.inertia_kg_m2.x, b.inertia_kg_m2.x},
                {"inertia_kg_m2.y", a.inertia_kg_m2.y, b.inertia_kg_m2.y},
                {"inertia_kg_m2.z", a.inertia_kg_m2.z, b.inertia_kg_m2.z},
                {"rotor_thrust_min_n", a.rotor_thrust_min_n, b.rotor_thrust_min_n},
                {"rotor_thrust_max_n", a.rotor_thrust_max_n, b.rotor_thrust_max_n},
                {"body_rate_xy_max_rad_s", a.body_rate_xy_max_rad_s, b.body_rate_xy_max_rad_s},
                {"body_rate_z_max_rad_s", a.body_rate_z_max_rad_s, b.body_rate_z_max_rad_s},
                {"gravity_m_s2", a.gravity_m_s2, b.gravity_m_s2}};
  for (const auto& f : fields)
    if (std::fabs(f.a - f.b) > 1e-3f * std::max(std::fabs(f.a), std::fabs(f.b)))
      return std::string(f.field) + " " + std::to_string(f.a) + " against " + std::to_string(f.b);
  return "";
}

std::string validateDroneParameters(const DroneParameters& p) {
  // Physical ranges, not just "finite and > 0": an inertia of 1e-30 is finite and positive and
  // turns the rate dynamics into inf - inf = NaN within one step. The bounds cover toy drones
  // (10 g, 2 cm arms) to heavy-lift airframes (1000 kg).
  auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(p.mass_kg, 0.01f, 1000.0f)) return "mass_kg must be in [0.01, 1000]";
  if (!in(p.arm_length_m, 0.01f, 10.0f)) return "arm_length_m must be in [0.01, 10]";
  if (!in(p.torque_constant_m, 1e-4f, 1.0f)) return "torque_constant_m must be in [1e-4, 1]";
  if (!in(p.inertia_kg_m2.x, 1e-6f, 1e4f) || !in(p.inertia_kg_m2.y, 1e-6f, 1e4f) || !in(p.inertia_kg_m2.z, 1e-6f, 1e4f))
    return "inertia_kg_m2 must have three entries in [1e-6, 1e4]";
  if (!in(p.rotor_thrust_min_n, 0.0f, 1e5f)) return "rotor_thrust_min_n must be in [0, 1e5]";
  if (!in(p.rotor_thrust_max_n, 0.0f, 1e5f) || p.rotor_thrust_max_n <= p.rotor_thrust_min_n)
    return "rotor_thrust_max_n must be in (rotor_thrust_min_n, 1e5]";
  if (!in(p.body_rate_xy_max_rad_s, 1e-3f, 100.0f)) return "body_rate_xy_max_rad_s must be in [0.001, 100]";
  if (!in(p.body_rate_z_max_rad_s, 1e-3f, 100.0f)) return "body_rate_z_max_rad_s must be in [0.001, 100]";
  if (!in(p.gravity_m_s2, 0.1f, 100.0f)) return "gravity_m_s2 must be in [0.1, 100]";
  if (4.0f * p.rotor_thrust_max_n <= p.mass_kg * p.gravity_m_s2)
    return "rotor_thrust_max_n too small: 4 rotors cannot lift mass_kg";
  // A rigid body's principal moments obey the triangle inequality; without it the gyroscopic
  // terms of Eq. 2.10 ((J_y - J_z) / J_x w_y w_z) can grow past any rate and the rollouts blow up.
  const Vec3& j = p.inertia_kg_m2;
  if (j.x > 1.0001f * (j.y + j.z) || j.y > 1.0001f * (j.x + j.z) || j.z > 1.0001f * (j.x + j.y))
    return "inertia_kg_m2: no entry may exceed the sum of the other two (a rigid body's principal moments)";
  return {};
}

DroneModel makeDroneModel(const DroneParameters& p) {
  DroneModel m;
  m.mass = p.mass_kg;
  m.inv_mass = 1.0f / p.mass_kg;
  m.inertia = p.inertia_kg_m2;
  m.inv_inertia = {1.0f / p.inertia_kg_m2.x, 1.0f / p.inertia_kg_m2.y, 1.0f / p.inertia_kg_m2.z};
  m.gravity = p.gravity_m_s2;
  // Eq. 2.12 (rotor order and signs as in the thesis; x configuration).
  const double a = p.arm_length_m / std::sqrt(2.0);
  const double c = p.torque_constant_m;
  Eigen::Matrix4d gamma;
  gamma << 1, 1, 1, 1,  //
      -a, a, a, -a,     //
      -a, a, -a, a,     //
      -c, -c, c, c;
  const Eigen::Matrix4d inv = gamma.inverse();
  for (int r = 0; r < 4; ++r) {
    for (int col = 0; col < 4; ++col) {
      m.allocation[r][col] = static_cast<float>(gamma(r, col));
      m.inv_allocation[r][col] = static_cast<float>(inv(r, col));
    }
  }
  m.rotor_min = p.rotor_thrust_min_n;
  m.rotor_max = p.rotor_thrust_max_n;
  m.thrust_min = 4.0f * p.rotor_thrust_min_n;
  m.thrust_max = 4.0f * p.rotor_thrust_max_n;
  m.rate_xy_max = p.body_rate_xy_max_rad_s;
  m.rate_z_max = p.body_rate_z_max_rad_s;
  m.hover_thrust = p.mass_kg * p.gravity_m_s2;
  return m;
}

const std::vector<DroneParameters>& dronePresets() {
  static const std::vector<DroneParameters> presets{thesisSimDrone(), mrsX500Drone()};
  return presets;
}

std::optional<DroneParameters> findDronePreset(const std::string& name) {
  for (const auto& p : dronePresets()) {
    if (p.name == name) return p;
  }
  return std::nullopt;
}

std::string dronePresetNames() {
  std::string names;
  for (const DroneParameters& p : dronePresets()) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

float thrustToThrottle(const DroneParameters& p, float collective_thrust_n) {
  const float t = std::fmax(collective_thrust_n, 0.0f);
  const float throttle = p.throttle.sqrt_gain > 0.0f
                             ? p.throttle.sqrt_gain * std::sqrt(t / 4.0f) + p.throttle.offset
                             : t / (4.0f * p.rotor_thrust_max_n);
  return std::fmin(std::fmax(throttle, 0.0f), 1.0f);
}

}  // namespace mppi::core
