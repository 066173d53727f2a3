#pragma once
// Eq. 4.3-4.4: distance of a rollout state to the reference state, with the quaternion
// distance of Eq. 4.7 for the attitude.
#include "core/state.hpp"

namespace mppi::core {

/// c_p, c_q, c_v, c_omega of Eq. 4.4 (thesis Table 5.2, except c_v: 2 instead of 0.1, the
/// damping that keeps a linear-reference flight from overshooting; see docs/tuning.md).
struct TrackingWeights {
  float position = 100.0f;
  float orientation = 0.01f;
  float velocity = 2.0f;
  float body_rate = 0.01f;
};

/// Eq. 4.4: rho_ref(x, x_ref).
MPPI_HD float trackingCost(const TrackingWeights& w, const State& x, const State& ref) {
  const float dq = quaternionDistance(x.orientation, ref.orientation);
  return w.position * squaredNorm(x.position - ref.position) + w.orientation * dq * dq +
         w.velocity * squaredNorm(x.velocity - ref.velocity) +
         w.body_rate * squaredNorm(x.body_rate - ref.body_rate);
}

}  // namespace mppi::core
