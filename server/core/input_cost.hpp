#pragma once
// Eq. 4.2: input and input-change weighting.
#include "state.hpp"

namespace mppi::core {

/// Diagonal R and R_Delta of Eq. 4.2 (thesis Table 5.2 defaults).
struct InputCostWeights {
  Control r{0.01f, {0.2f, 0.2f, 0.2f}};
  Control r_delta{0.01f, {0.2f, 0.2f, 0.2f}};
};

/// ||u||_R^2 + ||u - u_prev||_RDelta^2. The thrust is weighed as its offset from hover: the
/// thesis weighs the absolute thrust, which pulls every rollout towards sinking; the offset
/// keeps the term's minimum at the hover equilibrium while its curvature stays the same.
MPPI_HD float inputCost(const InputCostWeights& w, const Control& u, const Control& u_prev,
                        float hover_thrust) {
  const float ft = u.thrust - hover_thrust;
  const Control d = u - u_prev;
  return w.r.thrust * ft * ft + w.r.body_rate.x * u.body_rate.x * u.body_rate.x +
         w.r.body_rate.y * u.body_rate.y * u.body_rate.y +
         w.r.body_rate.z * u.body_rate.z * u.body_rate.z + w.r_delta.thrust * d.thrust * d.thrust +
         w.r_delta.body_rate.x * d.body_rate.x * d.body_rate.x +
         w.r_delta.body_rate.y * d.body_rate.y * d.body_rate.y +
         w.r_delta.body_rate.z * d.body_rate.z * d.body_rate.z;
}

}  // namespace mppi::core
