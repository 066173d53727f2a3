#pragma once
// The realistic plant's description of one airframe: everything the ideal model leaves out
// (motor speed dynamics, thrust from rotor speed, drag, the on-board rate controller and mixer).
// Data, not code: data/airframes/*.json, a format a user can write for their own drone
// (docs/realistic-plant.md); the MRS x500 of thesis Table 5.6 ships as data/airframes/mrs-x500.json.
#include <Eigen/Core>
#include <array>
#include <string>

#include "core/drone_model.hpp"

namespace mppi::sim {

struct Airframe {
  std::string name;
  float mass_kg = 0.0f;
  core::Vec3 inertia_kg_m2;  ///< diagonal of J
  float arm_length_m = 0.0f;
  /// Rotor thrust f = kf rpm^2 [N / rpm^2]; a motor command u in [0, 1] asks for
  /// rpm_min + (rpm_max - rpm_min) u.
  float thrust_coefficient = 0.0f;
  float rpm_min = 0.0f, rpm_max = 0.0f;
  float motor_time_constant_s = 0.0f;    ///< first-order lag of the rotor speed
  float yaw_torque_per_thrust_m = 0.0f;  ///< rotor drag torque per unit thrust
  /// Allocation: wrench (roll, pitch, yaw torque, thrust) = A f for rotor thrusts f. Rows roll and
  /// pitch are given per unit arm length, the yaw row per unit yaw_torque_per_thrust_m.
  std::array<std::array<float, 4>, 3> allocation_signs{};
  float drag_coefficient = 0.0f;  ///< quadratic drag: F = -c |v_air| v_air [N / (m/s)^2]
  /// Rate controller on board, per body axis: torque = J (kp e + kd de/dt), e = omega_ref - omega.
  core::Vec3 rate_kp, rate_kd;
  float plant_rate_hz = 250.0f;  ///< the plant's integration and rate-controller rate
  /// What the controller is told about this drone (limits the plant does not have itself).
  float body_rate_xy_max_rad_s = 0.0f, body_rate_z_max_rad_s = 0.0f;
  float gravity_m_s2 = 9.81f;

  float rotorThrustMin() const { return thrust_coefficient * rpm_min * rpm_min; }
  float rotorThrustMax() const { return thrust_coefficient * rpm_max * rpm_max; }
};

/// The allocation A: (roll, pitch, yaw torque, thrust) = A f for rotor thrusts f.
Eigen::Matrix4d allocationMatrix(const Airframe& a);

/// Parses an airframe file; throws std::runtime_error naming the field that is missing or out of range.
Airframe loadAirframe(const std::string& path);
/// The same from JSON text (`what` names the source in errors).
Airframe airframeFromJson(const std::string& text, const std::string& what);
/// Empty when the airframe is physically sensible, else what is wrong.
std::string validateAirframe(const Airframe& a);

/// The controller's model of this airframe (thesis Section 2.2): mass, arm, inertia, rotor
/// limits from the thrust map, and the throttle map (its inverse at the static rotor speed).
core::DroneParameters controllerModel(const Airframe& a);

}  // namespace mppi::sim
