#include "core/waypoint_progress.hpp"

#include <utility>

namespace mppi::core {

WaypointProgress::WaypointProgress(std::vector<Vec3> waypoints, float radius_m, int already_passed)
    : waypoints_(std::move(waypoints)), radius_sq_(radius_m * radius_m), next_(already_passed) {}

bool WaypointProgress::update(Vec3 position) {
  if (complete() || squaredNorm(position - waypoints_[next_]) > radius_sq_) return false;
  ++next_;
  return true;
}

}  // namespace mppi::core
