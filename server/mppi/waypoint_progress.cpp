#include "waypoint_progress.hpp"

#include <algorithm>
#include <utility>

namespace mppi {

WaypointProgress::WaypointProgress(std::vector<core::Vec3> waypoints, float radius_m)
    : waypoints_(std::move(waypoints)), radius_sq_(radius_m * radius_m) {}

bool WaypointProgress::update(core::Vec3 position) {
  // Looks one waypoint beyond the next only, so a track that returns near an old waypoint
  // cannot make the drone skip half the track.
  const int end = std::min(static_cast<int>(waypoints_.size()), next_ + 2);
  for (int i = next_; i < end; ++i) {
    if (core::squaredNorm(position - waypoints_[i]) <= radius_sq_) {
      next_ = i + 1;
      ++passed_;
      return true;
    }
  }
  return false;
}

}  // namespace mppi
