#include "sim_client/airframe.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/text_file.hpp"

namespace mppi::sim {
namespace {

using nlohmann::json;

float number(const json& j, const char* key, const std::string& what) {
  if (!j.contains(key)) throw std::runtime_error(what + ": \"" + key + "\" is missing");
  if (!j[key].is_number()) throw std::runtime_error(what + ": \"" + key + "\" must be a number");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) throw std::runtime_error(what + ": \"" + key + "\" must be finite");
  return static_cast<float>(v);
}

/// [x, y, z] (per body axis).
core::Vec3 vec3(const json& j, const char* key, const std::string& what) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3 || !j[key][0].is_number() ||
      !j[key][1].is_number() || !j[key][2].is_number())
    throw std::runtime_error(what + ": \"" + key + "\" must be an array of three numbers (x, y, z)");
  return {j[key][0].get<float>(), j[key][1].get<float>(), j[key][2].get<float>()};
}

float numberOr(const json& j, const char* key, float fallback, const std::string& what) {
  return j.contains(key) ? number(j, key, what) : fallback;
}

std::array<float, 4> row(const json& j, const char* key, const std::string& what) {
  const std::string name = what + ": allocation." + key;
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 4)
    throw std::runtime_error(name + " must be an array of four numbers (one per rotor)");
  std::array<float, 4> out{};
  for (int i = 0; i < 4; ++i) {
    if (!j[key][i].is_number()) throw std::runtime_error(name + " must be an array of four numbers (one per rotor)");
    out[static_cast<size_t>(i)] = j[key][i].get<float>();
  }
  return out;
}

}  // namespace

Eigen::Matrix4d allocationMatrix(const Airframe& a) {
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<size_t>(i);
    m(0, i) = a.allocation_signs[0][c] * a.arm_length_m;
    m(1, i) = a.allocation_signs[1][c] * a.arm_length_m;
    m(2, i) = a.allocation_signs[2][c] * a.yaw_torque_per_thrust_m;
    m(3, i) = 1.0;
  }
  return m;
}

Airframe airframeFromJson(const std::string& text, const std::string& what) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error(what + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::runtime_error(what + ": must be a JSON object");
  Airframe a;
  a.name = j.contains("name") && j["name"].is_string() ? j["name"].get<std::string>() : what;
  a.mass_kg = number(j, "mass_kg", what);
  a.inertia_kg_m2 = vec3(j, "inertia_kg_m2", what);
  a.arm_length_m = number(j, "arm_length_m", what);
  a.thrust_coefficient = number(j, "thrust_coefficient_n_per_rpm2", what);
  a.rpm_min = number(j, "rpm_min", what);
  a.rpm_max = number(j, "rpm_max", what);
  a.motor_time_constant_s = number(j, "motor_time_constant_s", what);
  a.yaw_torque_per_thrust_m = number(j, "yaw_torque_per_thrust_m", what);
  if (!j.contains("allocation") || !j["allocation"].is_object())
    throw std::runtime_error(what + ": \"allocation\" must be {\"roll\": [...], \"pitch\": [...], \"yaw\": [...]}");
  a.allocation_signs = {row(j["allocation"], "roll", what), row(j["allocation"], "pitch", what),
                        row(j["allocation"], "yaw", what)};
  a.drag_coefficient = number(j, "drag_coefficient_n_s2_m2", what);
  a.rate_kp = vec3(j, "rate_kp", what);
  a.rate_kd = vec3(j, "rate_kd", what);
  a.plant_rate_hz = numberOr(j, "plant_rate_hz", a.plant_rate_hz, what);
  a.body_rate_xy_max_rad_s = number(j, "body_rate_xy_max_rad_s", what);
  a.body_rate_z_max_rad_s = number(j, "body_rate_z_max_rad_s", what);
  a.gravity_m_s2 = numberOr(j, "gravity_m_s2", a.gravity_m_s2, what);
  if (const std::string problem = validateAirframe(a); !problem.empty())
    throw std::runtime_error(what + ": " + problem);
  return a;
}

Airframe loadAirframe(const std::string& path) {
  return airframeFromJson(core::readTextFile(path, "airframe file"), path);
}

std::string validateAirframe(const Airframe& a) {
  auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(a.inertia_kg_m2.x, 1e-6f, 1e4f) || !in(a.inertia_kg_m2.y, 1e-6f, 1e4f) || !in(a.inertia_kg_m2.z, 1e-6f, 1e4f))
    return "inertia_kg_m2 entries must be in [1e-6, 1e4]";
  if (!(a.thrust_coefficient > 0.0f)) return "thrust_coefficient_n_per_rpm2 must be positive";
  if (!in(a.rpm_min, 0.0f, 1e6f) || !in(a.rpm_max, 0.0f, 1e6f) || a.rpm_max <= a.rpm_min)
    return "rpm_min and rpm_max must satisfy 0 <= rpm_min < rpm_max";
  if (!in(a.motor_time_constant_s, 1e-4f, 10.0f)) return "motor_time_constant_s must be in [1e-4, 10]";
  if (!in(a.drag_coefficient, 0.0f, 1e3f)) return "drag_coefficient_n_s2_m2 must be in [0, 1000]";
  for (float k : {a.rate_kp.x, a.rate_kp.y, a.rate_kp.z})
    if (!in(k, 0.0f, 1e4f)) return "rate_kp entries must be in [0, 1e4]";
  for (float k : {a.rate_kd.x, a.rate_kd.y, a.rate_kd.z})
    if (!in(k, 0.0f, 1e3f)) return "rate_kd entries must be in [0, 1000]";
  if (!in(a.plant_rate_hz, 10.0f, 1e5f)) return "plant_rate_hz must be in [10, 1e5]";
  if (std::fabs(allocationMatrix(a).determinant()) < 1e-9)
    return "allocation (roll, pitch, yaw rows and the thrust row of ones) is singular: the rotors cannot produce every "
           "torque";
  // The rest is what the controller's model needs: the same checks as any session's model.
  return core::validateDroneParameters(controllerModel(a));
}

core::DroneParameters controllerModel(const Airframe& a) {
  core::DroneParameters p;
  p.name = a.name;
  p.mass_kg = a.mass_kg;
  p.arm_length_m = a.arm_length_m;
  p.torque_constant_m = a.yaw_torque_per_thrust_m;
  p.inertia_kg_m2 = a.inertia_kg_m2;
  p.rotor_thrust_min_n = a.rotorThrustMin();
  p.rotor_thrust_max_n = a.rotorThrustMax();
  p.body_rate_xy_max_rad_s = a.body_rate_xy_max_rad_s;
  p.body_rate_z_max_rad_s = a.body_rate_z_max_rad_s;
  p.gravity_m_s2 = a.gravity_m_s2;
  // The motor command whose static rotor speed gives T / 4 per rotor:
  // throttle = sqrt(T / 4) / ((rpm_max - rpm_min) sqrt(kf)) - rpm_min / (rpm_max - rpm_min)
  const float range = a.rpm_max - a.rpm_min;
  p.throttle = {1.0f / (range * std::sqrt(a.thrust_coefficient)), -a.rpm_min / range};
  return p;
}

}  // namespace mppi::sim
