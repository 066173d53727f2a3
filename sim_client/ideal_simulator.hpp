#pragma once
// The ideal simulator of thesis Section 5.2: the same model as the controller (core/dynamics),
// the command applied exactly, the state known exactly.
#include "core/dynamics.hpp"
#include "sim_client/plant.hpp"

namespace mppi::sim {

class IdealSimulator final : public Plant {
 public:
  IdealSimulator(const core::DroneModel& model, const core::State& initial) : model_(model), state_(initial) {}

  /// Integrates one control period with the command held (rotor limits, then RK4).
  void step(const core::Control& command, float dt) override {
    last_input_ = core::feasibleInput(model_, state_, command, dt);
    state_ = core::rk4Step(model_, state_, last_input_.thrust, last_input_.torque, dt);
  }

  const core::State& state() const override { return state_; }
  const float* rotorThrusts() const override { return last_input_.rotor; }
  const core::FeasibleInput& lastInput() const { return last_input_; }
  const core::DroneModel& model() const { return model_; }

 private:
  core::DroneModel model_;
  core::State state_;
  core::FeasibleInput last_input_;
};

}  // namespace mppi::sim
