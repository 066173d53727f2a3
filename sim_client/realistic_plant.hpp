#pragma once
// A plant that is not the controller's model (thesis 5.3): rotor speeds lag their commands, thrust
// grows with the square of the rotor speed, the air drags quadratically and can blow, and the
// commanded body rates go through an on-board PD rate controller and a mixer with desaturation,
// as on the MRS x500 (../shared/reference/mrs-x500-model.md). Parameters: sim_client/airframe.hpp.
#include <array>
#include <functional>

#include "core/dynamics.hpp"
#include "sim_client/airframe.hpp"
#include "sim_client/plant.hpp"

namespace mppi::sim {

class RealisticPlant final : public Plant {
 public:
  /// `wind` gives the air velocity [m/s] at a time [s] (empty: still air). Rotors start at the
  /// speed that hovers (`spun_up`) or at rest.
  RealisticPlant(const Airframe& airframe, const core::State& initial, bool spun_up = true,
                 std::function<core::Vec3(double)> wind = {});

  /// Integrates dt in steps of at most 1 / plant_rate_hz, the command held.
  void step(const core::Control& command, float dt) override;
  const core::State& state() const override { return state_; }
  const float* rotorThrusts() const override { return thrust_.data(); }

  const std::array<float, 4>& rotorSpeedsRpm() const { return rpm_; }
  /// The motor commands in [0, 1] of the last substep (after desaturation).
  const std::array<float, 4>& motorCommands() const { return motor_; }
  /// The motor command that holds the collective thrust (the throttle map).
  float throttleFor(float collective_thrust_n) const;
  double time() const { return time_s_; }
  const Airframe& airframe() const { return airframe_; }

 private:
  void substep(const core::Control& command, float h);
  void mix(float throttle, core::Vec3 torque);

  Airframe airframe_;
  core::DroneParameters params_;  ///< the airframe as the controller's model sees it (throttle map)
  core::DroneModel body_;         ///< mass, inertia, gravity for the rigid-body equations
  std::function<core::Vec3(double)> wind_;
  core::State state_;
  std::array<float, 4> rpm_{}, motor_{}, thrust_{};
  std::array<std::array<float, 4>, 4> allocation_{};      ///< (roll, pitch, yaw, thrust) = A f
  std::array<std::array<float, 4>, 4> inv_allocation_{};  ///< f = A^-1 (roll, pitch, yaw, thrust)
  core::Vec3 last_rate_error_;
  bool has_last_error_ = false;
  double time_s_ = 0.0;
};

}  // namespace mppi::sim
