#pragma once
// Eq. 5.1: an indicator cost for states inside an obstacle. Three shapes: vertical cylinders
// (the thesis's), spheres and axis-aligned boxes, in one struct so the rollouts test a flat array.
#include "core/vec_math.hpp"

namespace mppi::core {

enum class ObstacleShape : int { kCylinder = 0, kSphere = 1, kBox = 2 };

/// One obstacle. Cylinder: axis at (center.x, center.y), `radius`, between z_min and z_max.
/// Sphere: `center`, `radius`. Box: `center` +- `half_size` (axis-aligned). Unused fields stay 0.
struct Obstacle {
  ObstacleShape shape = ObstacleShape::kCylinder;
  Vec3 center;
  float radius = 0.0f;
  Vec3 half_size;
  float z_min = -1e30f;
  float z_max = 1e30f;

  static Obstacle cylinder(float x, float y, float radius, float z_min = -1e30f, float z_max = 1e30f) {
    Obstacle o;
    o.center = {x, y, 0.0f};
    o.radius = radius;
    o.z_min = z_min;
    o.z_max = z_max;
    return o;
  }
  static Obstacle sphere(Vec3 center, float radius) {
    Obstacle o;
    o.shape = ObstacleShape::kSphere;
    o.center = center;
    o.radius = radius;
    return o;
  }
  static Obstacle box(Vec3 min, Vec3 max) {
    Obstacle o;
    o.shape = ObstacleShape::kBox;
    o.center = 0.5f * (min + max);
    o.half_size = 0.5f * (max - min);
    return o;
  }
};

struct ObstacleCostParams {
  float collision_cost = 10000.0f;  ///< c_obs
  /// Added to every radius and half size: the drone is not a point, and the rollouts see it only
  /// every Δt. With 0 the slalom track (data/tracks/obstacles-slalom.json) had 1 collision in 4
  /// runs, with 0.1 m a missed waypoint in 8, with 0.2 m 8 of 8 clean (dev VM, CPU).
  float clearance_m = 0.2f;
};

/// Whether `p` is inside `o` grown by `clearance`. All three shapes' tests are computed and the
/// obstacle's own one selected with masks (& and |, no branches): a branch on the shape would
/// diverge on the GPU wherever a warp's rollouts meet different obstacles.
MPPI_HD bool inCollision(const Obstacle& o, Vec3 p, float clearance) {
  const float dx = p.x - o.center.x;
  const float dy = p.y - o.center.y;
  const float dz = p.z - o.center.z;
  const float r = o.radius + clearance;
  const float horizontal = dx * dx + dy * dy;
  const bool cylinder = (horizontal <= r * r) & (p.z >= o.z_min - clearance) & (p.z <= o.z_max + clearance);
  const bool sphere = horizontal + dz * dz <= r * r;
  const bool box = (fabsf(dx) <= o.half_size.x + clearance) & (fabsf(dy) <= o.half_size.y + clearance) &
                   (fabsf(dz) <= o.half_size.z + clearance);
  const int shape = static_cast<int>(o.shape);
  return ((shape == 0) & cylinder) | ((shape == 1) & sphere) | ((shape == 2) & box);
}

/// c_obs * 1[x in C_obs] for one state: the indicator of Eq. 5.1 (overlapping obstacles count once).
/// Every obstacle is tested, without an early exit: on the GPU a data-dependent exit split the
/// rollout loop into blocks the compiler could not overlap with the dynamics.
MPPI_HD float obstacleCost(const ObstacleCostParams& params, const Obstacle* obstacles, int count, Vec3 p) {
  bool inside = false;
  for (int i = 0; i < count; ++i) inside |= inCollision(obstacles[i], p, params.clearance_m);
  return inside ? params.collision_cost : 0.0f;
}

}  // namespace mppi::core
