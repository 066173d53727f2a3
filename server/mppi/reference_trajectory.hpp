#pragma once
// The reference x_ref that the tracking cost (Eq. 4.3) pulls the rollouts towards. Behind an
// interface so that the linear waypoint reference (thesis 5.3) and the motion-primitive reference
// (thesis 4.2-4.3) are interchangeable.
#include "core/state.hpp"

namespace mppi {

class ReferenceTrajectory {
 public:
  virtual ~ReferenceTrajectory() = default;
  /// The reference may not move past waypoint `index` (0-based) until the drone has passed it;
  /// its predicted samples still run on beyond it, so the drone is pulled through, not stopped.
  virtual void holdAtWaypoint(int index) = 0;
  /// Moves the reference on by one control period, given the latest measured state.
  virtual void advance(const core::State& measured, float dt) = 0;
  /// Writes `count` reference states for the times t + (j + 1) * step, j = 0..count-1.
  virtual void sample(float step, int count, core::State* out) const = 0;
  /// Arc length travelled by the reference so far [m] (for logs and waypoint skipping).
  virtual float progress() const = 0;
};

}  // namespace mppi
