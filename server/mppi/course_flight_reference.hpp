#pragma once
// The reference along a prepared mission's whole-course time-optimal flight (db/course_flight.hpp),
// flown by its own clock, time_scale times slower than solved.
//
// Why not the primitives of Alg. 6 here: each stored primitive is a flight that starts at rest at
// the waypoint before its triplet, so the reference changes pace and path at every waypoint and
// the x500 trails it by 1.6 m at the median; along one flight of the whole course, started with
// the drone, it keeps to the flight (docs/realistic-plant.md, 2026-12-22 fourth session: 1.67x ->
// 1.39x the time-optimal lap). The choices where the flight and the drone part:
// - The clock waits at each waypoint's time until the drone has passed it; the samples run on
//   beyond it, so a drone that is a little late is pulled through, not braked.
// - A drone that keeps the clock waiting longer than kMissedAfterS, or moves away from the waypoint
//   for kMovingAwayS while it waits, has missed it: the primitive reference (`fallback`) takes
//   over from where the drone is and turns it back to the waypoint. Once the drone has passed it,
//   the flight goes on from that waypoint's time.
// - Past the flight's end (its last waypoint) the reference goes on at the flight's last velocity
//   until the drone has passed that waypoint, then stands at the end, level.
#include <functional>
#include <memory>
#include <vector>

#include "server/mppi/primitive_source.hpp"
#include "server/mppi/reference_trajectory.hpp"

namespace mppi {

class CourseFlightReference final : public ReferenceTrajectory {
 public:
  /// The reference for the waypoints from `first_waypoint` on (indices as holdAtWaypoint's),
  /// started at `measured`.
  using Fallback = std::function<std::unique_ptr<ReferenceTrajectory>(const core::State& measured, int first_waypoint)>;

  /// How long the clock may wait at a waypoint before it counts as missed.
  static constexpr float kMissedAfterS = 0.5f;
  static constexpr float kMovingAwayS = 0.1f;
  /// A flight is flown only from where it starts: within this of the drone, at about rest.
  static constexpr float kStartWithinM = 0.5f;
  static constexpr float kStartSpeedBelowM_S = 0.5f;

  /// Whether `flight` can be flown from `start` (its first state near the drone, which is at rest).
  static bool fits(const CourseFlightMatch& flight, const core::State& start);

  /// `flight` through exactly `waypoints` (waypoint_times_s one per waypoint); `time_scale` > 0.
  /// Throws std::invalid_argument otherwise.
  CourseFlightReference(CourseFlightMatch flight, std::vector<core::Vec3> waypoints, float time_scale,
                        Fallback fallback);

  void holdAtWaypoint(int index) override;
  void advance(const core::State& measured, float dt) override;
  void sample(float step, int count, core::State* out) const override;
  ReferenceStatus status() const override;
  core::StartStateTarget startStateTarget() const override;
  std::optional<core::Control> inputAhead(float ahead_s) const override;

  /// Seconds along the flight, scaled (the time the drone has flown it).
  float clock() const { return clock_s_; }
  /// Whether the fallback flies now (a waypoint was missed and is not passed yet).
  bool fellBack() const { return fallback_ != nullptr; }
  /// Waypoints missed so far.
  int misses() const { return misses_; }

 private:
  core::State stateAt(float scaled_s) const;

  CourseFlightMatch flight_;
  std::vector<core::Vec3> waypoint_positions_;
  float time_scale_;
  Fallback make_fallback_;
  float clock_s_ = 0.0f;
  float held_s_ = 0.0f;  ///< how long the clock has waited at the next waypoint
  float away_s_ = 0.0f;  ///< ... while the drone moved away from it
  int misses_ = 0;
  int next_ = 0;
  std::unique_ptr<ReferenceTrajectory> fallback_;
  int fallback_first_ = 0;  ///< the waypoint the fallback started at
};

}  // namespace mppi
