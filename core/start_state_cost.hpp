#pragma once
// Eq. 4.9: pull the rollouts towards the start state x_0^pi of the next motion primitive, so that
// the drone reaches its waypoint in the state the primitive starts from. The term is rho_pi
// (Eq. 4.4 with the c^pi weights) at the rollout state nearest in 3D to the primitive's start,
// j* = argmin_{0 <= j <= N} |p_j - p_0^pi|, found while the rollout runs (no second pass).
#include "core/tracking_cost.hpp"

namespace mppi::core {

/// The start state the rollouts are pulled towards; inactive without a next primitive.
struct StartStateTarget {
  State state;          ///< x_0^pi
  bool active = false;
};

/// The running argmin of Eq. 4.9 for one rollout. Branch-free, so that every GPU thread of a warp
/// runs the same instructions whichever state is nearest.
struct NearestStartState {
  float best_d2 = 3.0e38f;  ///< |p_j* - p_0^pi|^2 so far
  float term = 0.0f;        ///< rho_pi(x_j*, x_0^pi)

  MPPI_HD void visit(const TrackingWeights& w, const State& x, const State& target) {
    const float d2 = squaredNorm(x.position - target.position);
    // A place, not a time-indexed sample: the nearest state's offset counts in every direction.
    TrackingWeights at_place = w;
    at_place.lag_share_ahead = 1.0f;
    at_place.lag_share_behind = 1.0f;
    const float c = trackingCost(at_place, x, target);
    const bool nearer = d2 < best_d2;  // ties keep the earlier state, as argmin does
    best_d2 = nearer ? d2 : best_d2;
    term = nearer ? c : term;
  }
};

}  // namespace mppi::core
