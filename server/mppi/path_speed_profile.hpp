#pragma once
// The speed a reference may have at each point of a polyline when it may not accelerate, brake
// or turn harder than `max_accel` (the linear reference's `reference_max_accel_m_s2`). The
// thesis's linear reference (5.3) moves at one speed from the first instant and turns on the
// spot at every waypoint; no drone can follow that, so the distance to it peaks after the start
// and after every corner (Table 5.8's d_ref). With this profile it starts from the drone's speed,
// slows before each corner to the speed of an arc that passes the waypoint `corner_cut_m` from
// it at lateral acceleration `max_accel`, and stops at the last waypoint. With `leg_time_s` each
// leg has its own cruise speed, the thesis's timing of n_steps steps per waypoint pair.
//   v(s) = min(cruise, min_i sqrt(cap_i^2 + 2 max_accel |s - s_i|))
// over the start, every corner and the end: the usual forward/backward profile, in closed form.
#include <vector>

#include "core/vec_math.hpp"

namespace mppi {

/// What limits the profile beside its cruise speed; max_accel_m_s2 <= 0: the cruise speed alone.
struct SpeedLimits {
  float max_accel_m_s2 = 0.0f;
  float corner_cut_m = 0.0f;     ///< how far from a corner the arc through it passes
  float start_speed_m_s = 0.0f;  ///< the drone's speed where the path starts
  /// > 0: each leg's cruise speed is its length over this time (the thesis's n_steps per pair)
  /// instead of the one cruise speed.
  float leg_time_s = 0.0f;
};

class PathSpeedProfile {
 public:
  /// `points`: the polyline (start first).
  PathSpeedProfile(const std::vector<core::Vec3>& points, float cruise_m_s, SpeedLimits limits);
  /// Speed at arc length s [m/s].
  float speedAt(float s) const;
  /// Arc length reached from s after dt at the profile's speed (never past `limit`).
  float advance(float s, float dt, float limit) const;
  /// The speed of the arc through a corner turning by `cos_turn` (cosine of the angle between
  /// the two directions) that passes `cut_m` from the corner at lateral acceleration `accel`.
  static float cornerSpeed(float cos_turn, float cut_m, float accel);

 private:
  struct Cap {
    float s;      ///< arc length of the point
    float speed;  ///< its speed limit
  };
  /// The leg that holds arc length s (with leg_time_s), and its cruise speed (or the one cruise).
  size_t legAt(float s) const;
  float cruiseAt(float s) const;

  float cruise_;
  float accel_;
  std::vector<Cap> caps_;
  std::vector<float> leg_end_s_;   ///< arc length where each leg ends (with leg_time_s only)
  std::vector<float> leg_cruise_;  ///< and its cruise speed
};

}  // namespace mppi
