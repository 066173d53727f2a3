#pragma once
// Eq. 4.3-4.4: distance of a rollout state to the reference state, with the quaternion
// distance of Eq. 4.7 for the attitude.
#include "core/state.hpp"

namespace mppi::core {

/// c_p, c_q, c_v, c_omega of Eq. 4.4 (thesis Table 5.2, except c_v: 2 instead of 0.1, the
/// damping that keeps a linear-reference flight from overshooting; see docs/tuning.md).
struct TrackingWeights {
  float position = 100.0f;
  float orientation = 0.01f;
  float velocity = 2.0f;
  float body_rate = 0.01f;
  /// Shares of c_p that the along-track ("lag") part of the position error pays, ahead of the
  /// sample and behind it; the cross-track ("contouring") part pays all of c_p. "Along" is the
  /// reference sample's own velocity, so a reference at rest has no direction and pays the full
  /// c_p. 1 and 1 are Eq. 4.4 as the thesis has it. Below 1 a rollout may run ahead of or behind
  /// the time-indexed sample at a small price while it keeps to its path - the lag/contour split
  /// of model predictive contouring control (Romero et al., 2022). Along a time-optimal primitive
  /// (0.35 ahead, 0.1 behind, with a 2.25 m leash) the laps are 2.1 % faster over 100 runs per
  /// evaluation track (docs/experiments.md, run 4 -> run 5); ahead pays more because a drone ahead of
  /// a time-optimal clock reaches the next corner faster than the primitive brakes for it. The
  /// linear reference flies 2.5 % slower with the split (docs/primitive-reference.md, "Contouring").
  float lag_share_ahead = 1.0f;
  float lag_share_behind = 1.0f;
};

/// |e|^2 with its component along the reference velocity `along` weighted by the lag shares.
/// Branch-free (a GPU warp runs one path); below 1e-4 (m/s)^2 the direction is undefined and e
/// counts in full.
MPPI_HD float positionError2(const TrackingWeights& w, const Vec3& e, const Vec3& along) {
  const float e2 = squaredNorm(e);
  const float a2 = squaredNorm(along);
  const float e_along = dot(e, along);
  const float lag2 = a2 > 1e-4f ? e_along * e_along / a2 : 0.0f;
  const float share = e_along > 0.0f ? w.lag_share_ahead : w.lag_share_behind;
  return e2 - (1.0f - share) * lag2;
}

/// Eq. 4.4: rho_ref(x, x_ref).
MPPI_HD float trackingCost(const TrackingWeights& w, const State& x, const State& ref) {
  const float dq = quaternionDistance(x.orientation, ref.orientation);
  return w.position * positionError2(w, x.position - ref.position, ref.velocity) + w.orientation * dq * dq +
         w.velocity * squaredNorm(x.velocity - ref.velocity) + w.body_rate * squaredNorm(x.body_rate - ref.body_rate);
}

}  // namespace mppi::core
