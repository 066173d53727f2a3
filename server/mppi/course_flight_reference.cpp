#include "server/mppi/course_flight_reference.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/state_interpolation.hpp"

namespace mppi {

bool CourseFlightReference::fits(const CourseFlightMatch& flight, const core::State& start) {
  return !flight.states.empty() && core::norm(flight.states.front().position - start.position) <= kStartWithinM &&
         core::norm(start.velocity) <= kStartSpeedBelowM_S;
}

CourseFlightReference::CourseFlightReference(CourseFlightMatch flight, std::vector<core::Vec3> waypoints,
                                             float time_scale, Fallback fallback)
    : flight_(std::move(flight)),
      waypoint_positions_(std::move(waypoints)),
      time_scale_(time_scale),
      make_fallback_(std::move(fallback)) {
  if (flight_.states.size() < 2 || !(flight_.time_step_s > 0.0f))
    throw std::invalid_argument("course flight: needs two states or more at a time step > 0");
  if (!(time_scale_ > 0.0f)) throw std::invalid_argument("course flight: time scale must be > 0");
  if (!make_fallback_) throw std::invalid_argument("course flight: needs a fallback reference");
  if (waypoint_positions_.size() != flight_.waypoint_times_s.size())
    throw std::invalid_argument("course flight: one waypoint time per waypoint");
}

void CourseFlightReference::holdAtWaypoint(int index) {
  if (index != next_) held_s_ = away_s_ = 0.0f;
  next_ = index;
  if (fallback_) fallback_->holdAtWaypoint(index - fallback_first_);
}

void CourseFlightReference::advance(const core::State& measured, float dt) {
  if (fallback_) {
    if (next_ <= fallback_first_) {
      fallback_->advance(measured, dt);
      return;
    }
    // The missed waypoint is passed: back onto the flight, its clock where it passes the last
    // waypoint passed (the next waypoint's wait takes up what the detour lost).
    fallback_.reset();
    clock_s_ = time_scale_ * flight_.waypoint_times_s[static_cast<size_t>(next_ - 1)];
  }
  clock_s_ += dt;
  if (next_ >= static_cast<int>(flight_.waypoint_times_s.size())) return;
  const core::Vec3 waypoint = waypoint_positions_[static_cast<size_t>(next_)];
  const float hold = time_scale_ * flight_.waypoint_times_s[static_cast<size_t>(next_)];
  if (clock_s_ < hold) return;
  clock_s_ = hold;
  held_s_ += dt;
  // Moving away from the waypoint while the clock waits for it: past its closest approach, missed.
  const bool away = core::dot(measured.velocity, waypoint - measured.position) < 0.0f;
  away_s_ = away ? away_s_ + dt : 0.0f;
  if (held_s_ > kMissedAfterS || away_s_ > kMovingAwayS) {
    fallback_first_ = next_;
    fallback_ = make_fallback_(measured, next_);
    held_s_ = away_s_ = 0.0f;
    ++misses_;
  }
}

core::State CourseFlightReference::stateAt(float scaled_s) const {
  const float f = std::max(scaled_s, 0.0f) / (time_scale_ * flight_.time_step_s);
  const size_t i = static_cast<size_t>(f);
  if (i + 1 >= flight_.states.size()) {
    core::State s = flight_.states.back();
    if (next_ < static_cast<int>(flight_.waypoint_times_s.size())) {
      // A waypoint not passed yet (the last, or one before it): on at the flight's last velocity
      // (Alg. 3's flights end free, at speed), so that the drone passes it at speed; a reference
      // that stopped there braked the drone on the last leg, 0.3 s a lap.
      const float beyond = std::max(scaled_s, 0.0f) - time_scale_ * flight_.duration();
      s.velocity = (1.0f / time_scale_) * s.velocity;
      s.position = s.position + beyond * s.velocity;
      s.body_rate = {};
      return s;
    }
    s.velocity = {};  // the course flown: at rest at the end, level
    s.body_rate = {};
    s.orientation = core::yawOnly(s.orientation);
    return s;
  }
  core::State s = core::interpolateState(flight_.states[i], flight_.states[i + 1], f - static_cast<float>(i));
  // Slowed down: the same path, its velocities and rates 1 / time_scale of the solved ones.
  s.velocity = (1.0f / time_scale_) * s.velocity;
  s.body_rate = (1.0f / time_scale_) * s.body_rate;
  return s;
}

void CourseFlightReference::sample(float step, int count, core::State* out) const {
  if (fallback_) {
    fallback_->sample(step, count, out);
    return;
  }
  for (int j = 0; j < count; ++j) out[j] = stateAt(clock_s_ + step * static_cast<float>(j + 1));
}

ReferenceStatus CourseFlightReference::status() const {
  if (fallback_) return fallback_->status();
  return {ReferenceStatus::Kind::kCourseFlight, flight_.flight_id};
}

core::StartStateTarget CourseFlightReference::startStateTarget() const {
  return fallback_ ? fallback_->startStateTarget() : core::StartStateTarget{};
}

std::optional<core::Control> CourseFlightReference::inputAhead(float ahead_s) const {
  return fallback_ ? fallback_->inputAhead(ahead_s) : std::nullopt;
}

}  // namespace mppi
