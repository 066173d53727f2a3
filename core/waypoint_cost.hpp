#pragma once
// Eq. 4.8: a reward for rollouts that pass through the neighbourhood of the next waypoints.
#include "core/vec_math.hpp"

namespace mppi::core {

struct WaypointReward {
  float reward = 10000.0f;  ///< c_w
  float radius_m = 0.5f;    ///< d_w: neighbourhood radius, also the "passed" distance
  /// c_p^w (thesis 5.3, Table 5.7): cost per metre of the rollout's closest approach to the next
  /// waypoint. Unlike Eq. 4.8's all-or-nothing reward it also ranks the rollouts that miss, which
  /// a slow drone whose horizon rarely reaches the neighbourhood needs. 0: off (thesis 5.2).
  float distance_weight = 0.0f;
};

MPPI_HD bool inWaypointNeighbourhood(const WaypointReward& w, Vec3 p, Vec3 waypoint) {
  return squaredNorm(p - waypoint) <= w.radius_m * w.radius_m;
}

/// The controller aims at and counts a waypoint only inside d_w less this fraction of it - both
/// the rollouts' reward (Eq. 4.8) and the server's "passed". The state it is sent carries
/// estimation noise, and a drone that skims the edge (seen: 1.0004 m from the waypoint with d_w =
/// 1 m) was counted as passed by the server while the truth - the simulator's judge, or the
/// mission - says it missed: the reference moved on and the waypoint was never flown again (4 of
/// 880 x500 runs with a 3 m leash). The reward shrinks with the count: with the reward at d_w the
/// rollouts aimed exactly at its edge, and a count at less than d_w then made the agile drone
/// fly back for waypoints it had passed (linear laps 1.44x -> 1.65x the time-optimal one).
/// 2 %: 2 cm at d_w 1 m, 1 cm at 0.5 m: at least three times the per-axis noise of the reference
/// estimate (3.5 mm).
inline constexpr float kControllerPassMargin = 0.02f;
MPPI_HD float controllerPassRadius(float waypoint_radius_m) {
  return waypoint_radius_m * (1.0f - kControllerPassMargin);
}

/// A course flight (db/course_flight.hpp) is solved to pass each waypoint within this share of
/// d_w, and a session flies one only if it was: the rest of d_w is the room its tracking error
/// needs. 0.45 at the x500's d_w 1 m: its 0.3 / 0.45 / 0.6 m flights, flown 1.1 times slower than
/// solved, passed 12/12, 12/12 and 7/12 runs, and 0.45 flew the fastest laps (31.02 s summed over
/// the evaluation tracks against 32.73 s; docs/realistic-plant.md, 2026-12-22 fourth session).
inline constexpr float kCourseToleranceShare = 0.45f;
inline float courseTolerance(float waypoint_radius_m) { return kCourseToleranceShare * waypoint_radius_m; }

}  // namespace mppi::core
