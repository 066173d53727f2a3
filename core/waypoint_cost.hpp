#pragma once
// Eq. 4.8: a reward for rollouts that pass through the neighbourhood of the next waypoints.
#include "core/vec_math.hpp"

namespace mppi::core {

struct WaypointReward {
  float reward = 10000.0f;  ///< c_w
  float radius_m = 0.5f;    ///< d_w: neighbourhood radius, also the "passed" distance
  /// c_p^w (thesis 5.3, Table 5.7): cost per metre of the rollout's closest approach to the next
  /// waypoint. Unlike Eq. 4.8's all-or-nothing reward it also ranks the rollouts that miss, which
  /// a slow drone whose horizon rarely reaches the neighbourhood needs. 0: off (thesis 5.2).
  float distance_weight = 0.0f;
};

MPPI_HD bool inWaypointNeighbourhood(const WaypointReward& w, Vec3 p, Vec3 waypoint) {
  return squaredNorm(p - waypoint) <= w.radius_m * w.radius_m;
}

}  // namespace mppi::core
