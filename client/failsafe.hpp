#pragma once
// What a client flies when commands go stale: level the attitude and hold altitude, using only
// the rate interface (the same one MPPI commands), so it works on any flight stack.
#include "core/drone_model.hpp"

namespace mppi::client {

struct FailsafeGains {
  float attitude = 8.0f;          ///< [1/s] body rate per unit of tilt (quaternion vector part)
  float vertical_velocity = 2.0f; ///< [1/s] thrust correction per m/s of climb or sink
};

inline core::Control failsafeHover(const core::DroneModel& m, const core::State& x, FailsafeGains g = {}) {
  const core::Quat q = x.orientation.w >= 0.0f ? x.orientation : -1.0f * x.orientation;
  core::Control u;
  // Roll and pitch back to level; yaw rate to zero.
  u.body_rate = {-2.0f * g.attitude * q.x, -2.0f * g.attitude * q.y, 0.0f};
  const float tilt_cos = core::bodyZAxis(q).z;
  const float accel = m.gravity - g.vertical_velocity * x.velocity.z;
  u.thrust = m.mass * accel / (tilt_cos > 0.3f ? tilt_cos : 0.3f);
  return core::clampToLimits(m, u);
}

}  // namespace mppi::client
