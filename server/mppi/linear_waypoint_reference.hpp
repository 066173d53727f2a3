#pragma once
// Thesis 5.3: the reference moves along the polyline start -> w_1 -> ... -> w_M at a constant
// speed, level attitude, zero body rates, and stops at the last waypoint. Unlike the thesis it
// is tied to the drone: it never leads the drone's projection on the path by more than
// `max_lead_m`, so a drone that falls behind is pulled along the path instead of across it, and
// it waits at a waypoint the drone has not passed yet, so a missed waypoint is flown again
// instead of lost (the thesis's reference ran on, and missed waypoints stayed missed). With a
// `max_accel` in its limits its speed follows a PathSpeedProfile (starts, corners and the end
// within that acceleration) instead of the thesis's one speed throughout.
#include <vector>

#include "server/mppi/path_speed_profile.hpp"
#include "server/mppi/reference_trajectory.hpp"

namespace mppi {

class LinearWaypointReference final : public ReferenceTrajectory {
 public:
  LinearWaypointReference(core::Vec3 start, const std::vector<core::Vec3>& waypoints, float speed_m_s, float max_lead_m,
                          SpeedLimits limits = {});
  void holdAtWaypoint(int index) override;
  void advance(const core::State& measured, float dt) override;
  void sample(float step, int count, core::State* out) const override;
  ReferenceStatus status() const override { return {status_kind_, 0}; }
  /// Arc length travelled by the reference so far [m].
  float progress() const { return s_; }
  /// Reported as the primitive reference's fallback when it stands in for one.
  void reportAsFallback() { status_kind_ = ReferenceStatus::Kind::kFallbackLinear; }
  float length() const { return cumulative_.back(); }
  /// The point of the path at arc length s (clamped to the path).
  core::Vec3 pointAt(float s) const;

 private:
  int segmentAt(float s) const;
  float project(core::Vec3 p) const;  ///< arc length of the closest path point near s_

  std::vector<core::Vec3> points_;   ///< start followed by the waypoints
  std::vector<float> cumulative_;    ///< arc length at each point
  PathSpeedProfile profile_;
  float max_lead_;
  float s_ = 0.0f;
  float hold_s_ = 0.0f;  ///< arc length of the waypoint the reference waits at
  /// How far past the held waypoint the predicted samples may run: max_lead minus the drone's
  /// distance to it. A far drone sees a reference that stops at the waypoint (no velocity pulling
  /// elsewhere), a close one a reference that runs on through it.
  float sample_allowance_ = 0.0f;
  ReferenceStatus::Kind status_kind_ = ReferenceStatus::Kind::kLinear;
};

}  // namespace mppi
