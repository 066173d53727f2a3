#pragma once
// What a flight flies: the ideal simulator (thesis 5.2, the controller's own model) or the
// realistic plant (thesis 5.3's role for the MRS simulator). The flight loop, its statistics and
// logs see only this interface; which plant is chosen by flag (mppi-sim --plant).
#include "core/state.hpp"

namespace mppi::sim {

class Plant {
 public:
  virtual ~Plant() = default;
  /// Flies one control period with the command (F_t, omega_d) held.
  virtual void step(const core::Control& command, float dt) = 0;
  /// The true state (what the estimator would see perfectly).
  virtual const core::State& state() const = 0;
  /// The rotor thrusts of the last step [N], for the logs.
  virtual const float* rotorThrusts() const = 0;
};

}  // namespace mppi::sim
