#pragma once
// Eq. 4.2: input and input-change weighting.
#include "core/state.hpp"

namespace mppi::core {

/// Diagonal R and R_Delta of Eq. 4.2. Defaults are a tenth of thesis Table 5.2: with white
/// noise of the thesis's Sigma, the input cost of the noise itself outweighed the tracking gain
/// a short horizon can show, and the drone hovered next to its reference (see docs/tuning.md).
struct InputCostWeights {
  Control r{0.001f, {0.02f, 0.02f, 0.02f}};
  Control r_delta{0.001f, {0.02f, 0.02f, 0.02f}};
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
