#include "server/mppi/linear_waypoint_reference.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {

using core::Vec3;

namespace {
std::vector<Vec3> polyline(Vec3 start, const std::vector<Vec3>& waypoints) {
  std::vector<Vec3> points{start};
  points.insert(points.end(), waypoints.begin(), waypoints.end());
  return points;
}
}  // namespace

LinearWaypointReference::LinearWaypointReference(Vec3 start, const std::vector<Vec3>& waypoints, float speed_m_s,
                                                 float max_lead_m, SpeedLimits limits)
    : points_(polyline(start, waypoints)), profile_(points_, speed_m_s, limits), max_lead_(max_lead_m) {
  cumulative_.push_back(0.0f);
  for (size_t i = 1; i < points_.size(); ++i)
    cumulative_.push_back(cumulative_.back() + core::norm(points_[i] - points_[i - 1]));
  hold_s_ = length();
}

void LinearWaypointReference::holdAtWaypoint(int index) {
  // points_[0] is the start, so waypoint i is points_[i + 1].
  hold_s_ = index + 1 < static_cast<int>(cumulative_.size()) ? cumulative_[index + 1] : length();
}

int LinearWaypointReference::segmentAt(float s) const {
  // Segment i runs from points_[i] to points_[i + 1]; zero-length segments are skipped naturally.
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const int idx = static_cast<int>(it - cumulative_.begin()) - 1;
  return std::clamp(idx, 0, std::max(0, static_cast<int>(points_.size()) - 2));
}

Vec3 LinearWaypointReference::pointAt(float s) const {
  if (points_.size() < 2) return points_.front();
  s = std::clamp(s, 0.0f, length());
  const int i = segmentAt(s);
  const float seg = cumulative_[i + 1] - cumulative_[i];
  const float t = seg > 0.0f ? (s - cumulative_[i]) / seg : 0.0f;
  return points_[i] + t * (points_[i + 1] - points_[i]);
}

float LinearWaypointReference::project(Vec3 p) const {
  if (points_.size() < 2) return 0.0f;
  // Only the segments around the reference are searched, so a track that crosses itself does not
  // make the reference jump to a later lap.
  const int current = segmentAt(s_);
  const int last = static_cast<int>(points_.size()) - 2;
  float best_s = s_;
  float best_d = INFINITY;
  for (int i = std::max(0, current - 1); i <= std::min(last, current + 1); ++i) {
    const Vec3 a = points_[i];
    const Vec3 ab = points_[i + 1] - a;
    const float len2 = core::squaredNorm(ab);
    const float t = len2 > 0.0f ? std::clamp(core::dot(p - a, ab) / len2, 0.0f, 1.0f) : 0.0f;
    const float d = core::squaredNorm(p - (a + t * ab));
    if (d < best_d) {
      best_d = d;
      best_s = cumulative_[i] + t * std::sqrt(len2);
    }
  }
  return best_s;
}

void LinearWaypointReference::advance(const core::State& measured, float dt) {
  const float along = project(measured.position);  // the drone's place on the path
  const float leash = along + max_lead_;
  const float next = std::min({profile_.advance(s_, dt, length()), leash, hold_s_});
  s_ = std::clamp(next, s_, length());  // never moves backwards
  sample_allowance_ = std::max(0.0f, max_lead_ - core::norm(measured.position - pointAt(hold_s_)));
  // A drone already beyond the waypoint along the path has missed it: no samples beyond it, so
  // it is pulled back. Otherwise the allowance, shrinking as the drone moves away, stops the
  // samples where a drone about max_lead / 2 past the waypoint stands, and it hovers there for
  // good (seen: 0.68 m beside the slalom's first waypoint for 17 s, 15 of 200 runs; the primitive
  // reference has the same rule).
  if (along > hold_s_ + 1e-3f) sample_allowance_ = 0.0f;
}

void LinearWaypointReference::sample(float step, int count, core::State* out) const {
  const float cap = std::min(length(), hold_s_ + sample_allowance_);
  float s = s_;
  for (int j = 0; j < count; ++j) {
    s = std::min(profile_.advance(s, step, length()), cap);
    core::State ref;
    ref.position = pointAt(s);
    if (s < cap && points_.size() >= 2) {
      const int i = segmentAt(s);
      const Vec3 d = points_[i + 1] - points_[i];
      const float len = core::norm(d);
      if (len > 0.0f) ref.velocity = (profile_.speedAt(s) / len) * d;
    }
    out[j] = ref;  // level attitude and zero rates: the default State
  }
}

}  // namespace mppi
