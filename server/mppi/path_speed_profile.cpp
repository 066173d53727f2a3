#include "server/mppi/path_speed_profile.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {

using core::Vec3;

float PathSpeedProfile::cornerSpeed(float cos_turn, float cut_m, float accel) {
  // An arc tangent to both legs with half interior angle b stays cut = R (1 / sin b - 1) from the
  // corner; sin b = cos(turn / 2).
  const float sin_b = std::sqrt(std::clamp(0.5f * (1.0f + cos_turn), 0.0f, 1.0f));
  if (sin_b >= 1.0f - 1e-6f) return INFINITY;  // straight on
  const float radius = cut_m * sin_b / (1.0f - sin_b);
  return std::sqrt(accel * radius);
}

PathSpeedProfile::PathSpeedProfile(const std::vector<Vec3>& points, float cruise_m_s, SpeedLimits limits)
    : cruise_(cruise_m_s), accel_(limits.max_accel_m_s2) {
  // One pass over the legs: their own cruise speeds (leg_time_s) and the caps at the start, every
  // corner and the end (max_accel_m_s2).
  const bool capped = accel_ > 0.0f && points.size() >= 2;
  if (capped) caps_.push_back({0.0f, std::max(0.0f, limits.start_speed_m_s)});
  float s = 0.0f;
  for (size_t i = 1; i < points.size(); ++i) {
    const Vec3 in = points[i] - points[i - 1];
    const float length = core::norm(in);
    s += length;
    if (limits.leg_time_s > 0.0f) {
      leg_end_s_.push_back(s);
      leg_cruise_.push_back(length / limits.leg_time_s);
    }
    if (!capped) continue;
    if (i + 1 == points.size()) {
      caps_.push_back({s, 0.0f});  // the reference stops at the last waypoint
      break;
    }
    const Vec3 out = points[i + 1] - points[i];
    const float lengths = length * core::norm(out);
    if (lengths <= 0.0f) continue;  // a repeated point turns nowhere
    caps_.push_back({s, cornerSpeed(core::dot(in, out) / lengths, limits.corner_cut_m, accel_)});
  }
}

size_t PathSpeedProfile::legAt(float s) const {
  // The first leg that ends beyond s; a leg of zero length ends where the one before it does and
  // is never chosen.
  const auto leg = std::upper_bound(leg_end_s_.begin(), leg_end_s_.end(), s) - leg_end_s_.begin();
  return std::min(static_cast<size_t>(leg), leg_end_s_.size() - 1);
}

float PathSpeedProfile::cruiseAt(float s) const { return leg_end_s_.empty() ? cruise_ : leg_cruise_[legAt(s)]; }

float PathSpeedProfile::speedAt(float s) const {
  float v = cruiseAt(s);
  for (const Cap& c : caps_) v = std::min(v, std::sqrt(c.speed * c.speed + 2.0f * accel_ * std::fabs(s - c.s)));
  return v;
}

float PathSpeedProfile::advance(float s, float dt, float limit) const {
  if (caps_.empty() && leg_end_s_.empty()) return std::min(s + cruise_ * dt, limit);
  if (caps_.empty()) {
    // Leg by leg, so a step that crosses a waypoint goes on at the next leg's speed: each leg then
    // takes its time exactly, whatever the step.
    float left = dt;
    while (left > 0.0f && s < limit) {
      const size_t leg = legAt(s);
      const float v = leg_cruise_[leg];
      const float end = leg + 1 < leg_end_s_.size() ? leg_end_s_[leg] : INFINITY;
      if (s + v * left <= end) return std::min(s + v * left, limit);
      left -= (end - s) / v;
      s = end;
    }
    return std::min(s, limit);
  }
  // v dt + a dt^2 / 2: exact while accelerating, and it gets a reference at rest moving.
  const float step = std::min(cruiseAt(s) * dt, speedAt(s) * dt + 0.5f * accel_ * dt * dt);
  return std::min(s + step, limit);
}

}  // namespace mppi
