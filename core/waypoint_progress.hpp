#pragma once
// Which waypoint comes next. A waypoint counts as passed when the drone comes within d_w of it,
// strictly in order: nothing is skipped, because tracks often come back close to an earlier
// waypoint, and the reference waits at a waypoint until it is passed (no drone gets stuck).
#include <vector>

#include "core/vec_math.hpp"

namespace mppi::core {

class WaypointProgress {
 public:
  /// `already_passed`: the first waypoints count as passed (a task changed mid-flight).
  WaypointProgress(std::vector<Vec3> waypoints, float radius_m, int already_passed = 0);
  /// Updates with a measured position; returns true when this position passed a waypoint.
  bool update(Vec3 position);
  int next() const { return next_; }
  int passed() const { return next_; }
  bool complete() const { return next_ >= static_cast<int>(waypoints_.size()); }
  const std::vector<Vec3>& waypoints() const { return waypoints_; }

 private:
  std::vector<Vec3> waypoints_;
  float radius_sq_;
  int next_ = 0;
};

}  // namespace mppi::core
