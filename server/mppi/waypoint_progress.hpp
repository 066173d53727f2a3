#pragma once
// Which waypoint comes next. A waypoint counts as passed when the drone comes within d_w of it,
// in order; reaching the waypoint after the next one first skips the next one (it is missed).
#include <vector>

#include "core/vec_math.hpp"

namespace mppi {

class WaypointProgress {
 public:
  WaypointProgress(std::vector<core::Vec3> waypoints, float radius_m);
  /// Updates with a measured position; returns true when this position passed a waypoint.
  bool update(core::Vec3 position);
  int next() const { return next_; }
  int passed() const { return passed_; }
  bool complete() const { return next_ >= static_cast<int>(waypoints_.size()); }
  const std::vector<core::Vec3>& waypoints() const { return waypoints_; }

 private:
  std::vector<core::Vec3> waypoints_;
  float radius_sq_;
  int next_ = 0;
  int passed_ = 0;
};

}  // namespace mppi
