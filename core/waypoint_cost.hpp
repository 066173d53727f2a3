#pragma once
// Eq. 4.8: a reward for rollouts that pass through the neighbourhood of the next waypoints.
#include "core/vec_math.hpp"

namespace mppi::core {

struct WaypointReward {
  float reward = 10000.0f;  ///< c_w
  float radius_m = 0.5f;    ///< d_w: neighbourhood radius, also the "passed" distance
};

MPPI_HD bool inWaypointNeighbourhood(const WaypointReward& w, Vec3 p, Vec3 waypoint) {
  return squaredNorm(p - waypoint) <= w.radius_m * w.radius_m;
}

}  // namespace mppi::core
