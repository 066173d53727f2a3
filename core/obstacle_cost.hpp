#pragma once
// Eq. 5.1: an indicator cost for states inside an obstacle, here vertical cylinders.
#include "core/vec_math.hpp"

namespace mppi::core {

/// A vertical cylinder around (center_x, center_y) between z_min and z_max.
struct Cylinder {
  float center_x = 0.0f;
  float center_y = 0.0f;
  float radius = 0.0f;
  float z_min = -1e30f;
  float z_max = 1e30f;
};

struct ObstacleCostParams {
  float collision_cost = 10000.0f;  ///< c_obs
  float clearance_m = 0.0f;         ///< added to every radius (the drone's own size)
};

MPPI_HD bool inCollision(const Cylinder& c, Vec3 p, float clearance) {
  const float dx = p.x - c.center_x;
  const float dy = p.y - c.center_y;
  const float r = c.radius + clearance;
  // & instead of &&: three comparisons and no branches.
  return (dx * dx + dy * dy <= r * r) & (p.z >= c.z_min - clearance) & (p.z <= c.z_max + clearance);
}

/// c_obs * 1[x in C_obs] for one state: the indicator of Eq. 5.1 (overlapping obstacles count once).
/// Every obstacle is tested, without an early exit: on the GPU a data-dependent exit split the
/// rollout loop into blocks the compiler could not overlap with the dynamics.
MPPI_HD float obstacleCost(const ObstacleCostParams& params, const Cylinder* obstacles, int count,
                           Vec3 p) {
  bool inside = false;
  for (int i = 0; i < count; ++i) inside |= inCollision(obstacles[i], p, params.clearance_m);
  return inside ? params.collision_cost : 0.0f;
}

}  // namespace mppi::core
