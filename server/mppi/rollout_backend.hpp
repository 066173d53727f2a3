#pragma once
// Where rollouts run. A backend takes one iteration's problem and returns the improved nominal
// sequence (Alg. 2 lines 5-14: rollouts, costs, weights, weighted update), so that a GPU backend
// can keep the K x N disturbances on the device and send back only N controls.
#include <stdexcept>
#include <string>

#include "core/rollout.hpp"
#include "core/weights.hpp"

namespace mppi {

struct IterationStats {
  core::WeightSummary weights;
  float nominal_cost = 0.0f;  ///< S_0, the cost of the noise-free rollout
};

/// Thrown by improve() when the server cancelled its solves (shutdown): the session ends with
/// UNAVAILABLE instead of finishing a long iteration nobody will receive.
struct SolveCancelled : std::runtime_error {
  SolveCancelled() : std::runtime_error("solve cancelled: the server is shutting down") {}
};

class RolloutBackend {
 public:
  virtual ~RolloutBackend() = default;
  virtual std::string name() const = 0;
  /// Runs problem.rollouts rollouts of `problem` and writes the updated nominal (Eq. 2.9) of
  /// length problem.horizon_steps to `updated_nominal` (which may alias problem.nominal).
  virtual IterationStats improve(const core::RolloutProblem& problem, core::Control* updated_nominal) = 0;
};

}  // namespace mppi
