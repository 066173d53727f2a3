#pragma once
// Drone models as data. DroneParameters is what a user states (host side, with a name);
// DroneModel is the derived, plain-old-data form that rollouts read on the CPU and the GPU.
#include <optional>
#include <string>
#include <vector>

#include "core/state.hpp"

namespace mppi::core {

/// Maps collective thrust [N] to a normalized throttle in [0, 1] for rate interfaces that take
/// throttle (PX4, MRS): throttle = sqrt_gain * sqrt(T / 4) + offset, or T / (4 T_max) when the
/// gain is zero (no measured motor curve).
struct ThrottleMap {
  float sqrt_gain = 0.0f;
  float offset = 0.0f;
};

struct DroneParameters {
  std::string name;
  float mass_kg = 0.0f;
  float arm_length_m = 0.0f;           ///< l in Eq. 2.12
  float torque_constant_m = 0.0f;      ///< c_tf in Eq. 2.12 (rotor torque per unit thrust)
  Vec3 inertia_kg_m2;                  ///< diagonal of J
  float rotor_thrust_min_n = 0.0f;     ///< T_min, Eq. 2.17
  float rotor_thrust_max_n = 0.0f;     ///< T_max, Eq. 2.17
  float body_rate_xy_max_rad_s = 0.0f; ///< omega_xy,max (Table 5.1)
  float body_rate_z_max_rad_s = 0.0f;  ///< omega_z,max (Table 5.1)
  float gravity_m_s2 = 9.81f;
  ThrottleMap throttle;
};

/// Derived model: everything a rollout needs, no pointers, no strings (copyable to the GPU).
struct DroneModel {
  float mass = 0.0f;
  float inv_mass = 0.0f;
  Vec3 inertia;
  Vec3 inv_inertia;
  float gravity = 9.81f;
  float allocation[4][4] = {};      ///< Gamma, Eq. 2.12: [F_t, tau] = Gamma T
  float inv_allocation[4][4] = {};  ///< Gamma^-1, Eq. 2.16
  float rotor_min = 0.0f;
  float rotor_max = 0.0f;
  float thrust_min = 0.0f;          ///< 4 T_min
  float thrust_max = 0.0f;          ///< 4 T_max
  float rate_xy_max = 0.0f;
  float rate_z_max = 0.0f;
  float hover_thrust = 0.0f;        ///< m g
};

/// Returns an empty string when the parameters describe a flyable drone, else a message that
/// names the offending field (used for INVALID_ARGUMENT at the service boundary).
std::string validateDroneParameters(const DroneParameters& p);

/// Where `a` is not the drone `b` ("mass_kg 3.000000 against 2.000000": the first parameter of
/// its dynamics off by more than 0.1 %), or "" when it is. Neither the name nor the throttle map
/// (which only converts the command for the client) is compared. Primitives are found by the
/// model's name, so a model that borrows a preset's name must be that drone.
std::string droneDifference(const DroneParameters& a, const DroneParameters& b);

/// Builds the derived model (inverts the allocation matrix). Expects validated parameters.
DroneModel makeDroneModel(const DroneParameters& p);

/// The shipped presets: "thesis-sim" (thesis Table 5.1) and "mrs-x500" (Table 5.6).
const std::vector<DroneParameters>& dronePresets();
std::optional<DroneParameters> findDronePreset(const std::string& name);
/// "thesis-sim, mrs-x500": the presets' names, for help texts and errors.
std::string dronePresetNames();

float thrustToThrottle(const DroneParameters& p, float collective_thrust_n);

/// Clamps a command to the collective-thrust and body-rate limits (done before every rollout).
MPPI_HD Control clampToLimits(const DroneModel& m, Control u) {
  u.thrust = clampf(u.thrust, m.thrust_min, m.thrust_max);
  u.body_rate.x = clampf(u.body_rate.x, -m.rate_xy_max, m.rate_xy_max);
  u.body_rate.y = clampf(u.body_rate.y, -m.rate_xy_max, m.rate_xy_max);
  u.body_rate.z = clampf(u.body_rate.z, -m.rate_z_max, m.rate_z_max);
  return u;
}

/// Zero rates at hover thrust: the initial nominal command and the failsafe.
MPPI_HD Control hoverControl(const DroneModel& m) { return {m.hover_thrust, Vec3{}}; }

}  // namespace mppi::core
