#pragma once
// The reference x_ref that the tracking cost (Eq. 4.3) pulls the rollouts towards. Behind an
// interface so that the linear waypoint reference (thesis 5.3) and the motion-primitive reference
// (thesis 4.2-4.3) are interchangeable.
#include <cstdint>
#include <optional>

#include "core/start_state_cost.hpp"
#include "core/state.hpp"

namespace mppi {

/// What a reference is following right now (reported in every command).
struct ReferenceStatus {
  enum class Kind { kLinear, kPrimitive, kFallbackLinear, kCourseFlight } kind = Kind::kLinear;
  std::int64_t primitive_id = 0;  ///< the primitive tracked (kPrimitive), the course flight's id (kCourseFlight)
};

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

  virtual ReferenceStatus status() const { return {}; }
  /// The start state the rollouts are pulled towards (Eq. 4.9); inactive by default.
  virtual core::StartStateTarget startStateTarget() const { return {}; }
  /// The stored input (F_t, omega_d) at `ahead_s` after the reference's current time, for the
  /// tail of the nominal (Alg. 2 line 17); nothing where the reference has no inputs.
  virtual std::optional<core::Control> inputAhead(float /*ahead_s*/) const { return std::nullopt; }
};

}  // namespace mppi
