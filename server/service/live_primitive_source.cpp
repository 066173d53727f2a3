#include "server/service/live_primitive_source.hpp"

#include <chrono>

namespace mppi::service {

std::optional<PrimitiveMatch> LivePrimitiveSource::find(const std::string& model, core::Vec3 w1, core::Vec3 w2,
                                                        core::Vec3 w3) const {
  const auto t0 = std::chrono::steady_clock::now();
  const auto snapshot = index_.snapshot();
  std::optional<PrimitiveMatch> match;
  if (snapshot->hasModel(model)) {
    db::QueryResult r = snapshot->queryPrimitiveOnly(model, w1, w2, w3);
    if (r.source != db::QuerySource::kLinearInterpolation) {
      match.emplace();
      match->primitive_id = r.primitive_id;
      match->from_neighbour_bin = r.source == db::QuerySource::kNeighbourBin;
      match->time_step_s = r.time_step_s;
      match->w2_index = r.w2_index;
      match->w3_index = r.w3_index;
      match->states = std::move(r.states);
      match->controls = std::move(r.controls);
    }
  }
  if (metrics_) metrics_->observePrimitiveQuery(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return match;
}

std::optional<CourseFlightMatch> LivePrimitiveSource::findCourseFlight(const std::string& model,
                                                                       const std::vector<core::Vec3>& waypoints,
                                                                       const std::vector<core::Obstacle>& obstacles,
                                                                       double max_tolerance_m) const {
  const auto snapshot = index_.snapshot();
  const db::CourseFlight* f = snapshot->courseFlight(model, db::courseKey(waypoints, obstacles), max_tolerance_m);
  if (f == nullptr) return std::nullopt;
  return CourseFlightMatch{f->id, f->tolerance_m, f->time_step_s, f->states, f->waypoint_times_s};
}

std::size_t LivePrimitiveSource::primitiveCount(const std::string& model) const {
  const auto snapshot = index_.snapshot();
  return snapshot->hasModel(model) ? snapshot->primitives(model) : 0;
}

}  // namespace mppi::service
