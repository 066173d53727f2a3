#include "server/mppi/primitive_waypoint_reference.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/state_interpolation.hpp"

namespace mppi {

using core::Vec3;

PrimitiveWaypointReference::PrimitiveWaypointReference(const core::State& start, std::vector<Vec3> waypoints,
                                                       const PrimitiveSource& source, std::string model,
                                                       float speed_m_s, float max_lead_m, SpeedLimits linear_limits)
    : waypoints_(std::move(waypoints)),
      source_(source),
      model_(std::move(model)),
      speed_(speed_m_s),
      max_lead_(max_lead_m),
      linear_limits_(linear_limits) {
  startLinear(start);  // the first leg: no waypoint passed yet
  upcoming_ = query(0);
  upcoming_first_ = 0;
}

std::optional<PrimitiveMatch> PrimitiveWaypointReference::query(int first) {
  if (first + 2 >= static_cast<int>(waypoints_.size())) return std::nullopt;  // no triplet left
  auto match = source_.find(model_, waypoints_[first], waypoints_[first + 1], waypoints_[first + 2]);
  if (!match || match->states.empty() || match->time_step_s <= 0.0f) {
    ++missed_queries_;
    return std::nullopt;
  }
  return match;
}

void PrimitiveWaypointReference::startLinear(const core::State& measured) {
  const int m = static_cast<int>(waypoints_.size());
  linear_first_ = std::min(next_, m - 1);  // after the last waypoint: hold at it
  SpeedLimits limits = linear_limits_;
  limits.start_speed_m_s = core::norm(measured.velocity);
  linear_ = std::make_unique<LinearWaypointReference>(
      measured.position, std::vector<Vec3>(waypoints_.begin() + linear_first_, waypoints_.end()), speed_, max_lead_,
      limits);
  linear_->reportAsFallback();
}

int PrimitiveWaypointReference::nearestSample(const Tracked& t, Vec3 p, int from, int to) const {
  const auto& s = t.match.states;
  from = std::clamp(from, 0, static_cast<int>(s.size()) - 1);
  to = std::clamp(to, from, static_cast<int>(s.size()) - 1);
  int best = from;
  float best_d = core::squaredNorm(s[from].position - p);
  for (int j = from + 1; j <= to; ++j) {
    const float d = core::squaredNorm(s[j].position - p);
    if (d < best_d) {
      best_d = d;
      best = j;
    }
  }
  return best;
}

void PrimitiveWaypointReference::passWaypoints(const core::State& measured) {
  handled_ = next_;
  const int passed = next_ - 1;
  const float ts_window = 1.0f;                  // where the drone may be along a primitive that just took over [s]
  if (upcoming_ && upcoming_first_ == passed) {  // the primitive from the passed waypoint takes over
    Tracked t;
    t.match = std::move(*upcoming_);
    t.first_waypoint = passed;
    t.nearest = nearestSample(t, measured.position, 0, static_cast<int>(ts_window / t.match.time_step_s));
    t.clock_s = static_cast<float>(t.nearest) * t.match.time_step_s;
    bendOntoWaypoints(t);
    current_ = std::move(t);
    linear_.reset();
  } else if (!(current_ && current_->first_waypoint + 2 >= next_ && next_ < static_cast<int>(waypoints_.size()))) {
    // Nothing starts here and the current primitive does not lead to the next waypoint.
    current_.reset();
  }
  upcoming_ = query(next_);
  upcoming_first_ = next_;
  if (!current_ && (!linear_ || linear_first_ != next_)) startLinear(measured);
}

void PrimitiveWaypointReference::bendOntoWaypoints(Tracked& t) const {
  auto& s = t.match.states;
  const int last = static_cast<int>(s.size()) - 1;
  const int j2 = std::clamp(t.match.w2_index, 1, last);
  const int j3 = std::clamp(t.match.w3_index, j2, last);
  const Vec3 e2 = waypoints_[t.first_waypoint + 1] - s[j2].position;
  const Vec3 e3 = waypoints_[t.first_waypoint + 2] - s[j3].position;
  const float ts = t.match.time_step_s;
  const Vec3 rate2 = (1.0f / (ts * static_cast<float>(j2))) * e2;
  const Vec3 rate3 = j3 > j2 ? (1.0f / (ts * static_cast<float>(j3 - j2))) * (e3 - e2) : Vec3{};
  for (int j = 1; j <= last; ++j) {
    if (j <= j2) {
      s[j].position = s[j].position + (static_cast<float>(j) / static_cast<float>(j2)) * e2;
      s[j].velocity = s[j].velocity + rate2;
    } else if (j <= j3) {
      s[j].position = s[j].position + e2 + (static_cast<float>(j - j2) / static_cast<float>(j3 - j2)) * (e3 - e2);
      s[j].velocity = s[j].velocity + rate3;
    } else {
      s[j].position = s[j].position + e3;
    }
  }
}

void PrimitiveWaypointReference::updateHold(Tracked& t, const core::State& measured) const {
  const float ts = t.match.time_step_s;
  const int last = static_cast<int>(t.match.states.size()) - 1;
  const float end = static_cast<float>(last) * ts;
  const int ahead = next_ - t.first_waypoint;  // 1: the next waypoint is w2, 2: w3
  if (ahead < 1 || ahead > 2) {
    t.hold_s = t.sample_cap_s = end;
    return;
  }
  const int j = std::clamp(ahead == 1 ? t.match.w2_index : t.match.w3_index, 0, last);
  t.hold_s = static_cast<float>(j) * ts;
  const float speed = std::max(core::norm(t.match.states[j].velocity), 1.0f);
  const float left = std::max(0.0f, max_lead_ - core::norm(measured.position - waypoints_[next_]));
  t.sample_cap_s = std::min(end, t.hold_s + left / speed);
  // A drone already beyond the waypoint along the primitive has missed it: no samples beyond it,
  // so it is pulled back. Otherwise a drone standing max_lead / 2 past the waypoint would see the
  // samples stop exactly where it stands (the allowance shrinks as it moves away), and hover
  // there for good (seen: 0.77 m from the waypoint for 22 s).
  if (t.nearest > j) {
    t.sample_cap_s = t.hold_s;
    return;
  }
  // On course: flying straight on, the drone would pass within kOnCourseMissM of the waypoint
  // within kOnCourseLookaheadS. Then it does not need to be slowed towards a stop beyond the
  // waypoint, and the samples run on along the primitive (the drone passes at speed); off course
  // they stop as above, so that it brakes and hits the waypoint instead of overshooting it
  // (docs/primitive-reference.md, second sweep: 1.36x -> 1.34x alone, 1.29x with lambda 10 and
  // K 2048; without the stop altogether the drone overshot, 1.77x).
  const core::Vec3 to_waypoint = waypoints_[next_] - measured.position;
  const float speed2 = core::dot(measured.velocity, measured.velocity);
  const float closest_s =
      speed2 > 1e-6f ? std::clamp(core::dot(to_waypoint, measured.velocity) / speed2, 0.0f, kOnCourseLookaheadS) : 0.0f;
  if (core::norm(to_waypoint - closest_s * measured.velocity) < kOnCourseMissM) t.sample_cap_s = end;
}

void PrimitiveWaypointReference::advance(const core::State& measured, float dt) {
  if (next_ != handled_) passWaypoints(measured);
  if (!current_) {
    linear_->holdAtWaypoint(next_ - linear_first_);
    linear_->advance(measured, dt);
    return;
  }
  Tracked& t = *current_;
  const float ts = t.match.time_step_s;
  // The leash: the clock runs at the flight's pace but stays within max_lead_m of the sample
  // nearest the drone (searched near the last one, so a primitive that loops does not jump).
  t.nearest = nearestSample(t, measured.position, t.nearest - 20, t.nearest + 100);
  const float local_speed = std::max(core::norm(t.match.states[t.nearest].velocity), 1.0f);
  const float leash = static_cast<float>(t.nearest) * ts + max_lead_ / local_speed;
  updateHold(t, measured);
  t.clock_s = std::max(t.clock_s, std::min({t.clock_s + dt, leash, t.hold_s}));  // never backwards
}

core::State PrimitiveWaypointReference::stateAt(const Tracked& t, float time_s) const {
  const auto& s = t.match.states;
  const float f = std::max(time_s, 0.0f) / t.match.time_step_s;
  const int i = static_cast<int>(f);
  if (i + 1 >= static_cast<int>(s.size())) return s.back();
  return core::interpolateState(s[i], s[i + 1], f - static_cast<float>(i));
}

void PrimitiveWaypointReference::sample(float step, int count, core::State* out) const {
  if (!current_) {
    linear_->sample(step, count, out);
    return;
  }
  const Tracked& t = *current_;
  for (int j = 0; j < count; ++j) {
    const float time = t.clock_s + step * static_cast<float>(j + 1);
    out[j] = stateAt(t, std::min(time, t.sample_cap_s));
    // Where the samples stop (waiting at a waypoint not yet passed, or the primitive's end, which
    // is w3 itself: Alg. 3's flights end free there) the reference is at rest and level, as the
    // linear one waits. The primitive's own state there asks for its speed and tilt at a point
    // that stands still; the drone cannot have both and hovered 1.6 m beside w3 for 17 s with
    // the rates chattering (eval-2, seed 1, before this).
    if (time >= t.sample_cap_s) {
      out[j].velocity = {};
      out[j].body_rate = {};
      out[j].orientation = core::yawOnly(out[j].orientation);
    }
  }
}

ReferenceStatus PrimitiveWaypointReference::status() const {
  if (current_) return {ReferenceStatus::Kind::kPrimitive, current_->match.primitive_id};
  return linear_->status();
}

core::StartStateTarget PrimitiveWaypointReference::startStateTarget() const {
  core::StartStateTarget target;
  if (upcoming_ && upcoming_first_ == next_) {
    target.state = upcoming_->states.front();
    target.active = true;
  }
  return target;
}

std::optional<core::Control> PrimitiveWaypointReference::inputAhead(float ahead_s) const {
  if (!current_ || current_->match.controls.empty()) return std::nullopt;
  const auto& u = current_->match.controls;
  const float f = (current_->clock_s + ahead_s) / current_->match.time_step_s;
  const int i = std::clamp(static_cast<int>(std::lround(f)), 0, static_cast<int>(u.size()) - 1);
  return u[i];
}

}  // namespace mppi
