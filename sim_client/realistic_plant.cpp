#include "sim_client/realistic_plant.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace mppi::sim {
namespace {

using core::Vec3;

/// Eq. 2.10 (core::derivative, the controller's own rigid body) plus the quadratic drag of the
/// air-relative velocity, which the controller's model does not have.
core::StateDerivativeT<float> derivativeWithDrag(const core::DroneModel& body, float drag, const core::State& x,
                                                 float thrust, Vec3 torque, Vec3 air) {
  core::StateDerivativeT<float> d = core::derivative(body, x, thrust, torque);
  const Vec3 v_air = x.velocity - air;
  d.velocity = d.velocity + (-drag * core::norm(v_air) * body.inv_mass) * v_air;
  return d;
}

}  // namespace

RealisticPlant::RealisticPlant(const Airframe& airframe, const core::State& initial, bool spun_up,
                               std::function<Vec3(double)> wind)
    : airframe_(airframe),
      params_(controllerModel(airframe)),
      body_(core::makeDroneModel(params_)),
      wind_(std::move(wind)),
      state_(initial) {
  const Eigen::Matrix4d a = allocationMatrix(airframe);
  const Eigen::Matrix4d inv = a.inverse();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      allocation_[static_cast<size_t>(r)][static_cast<size_t>(c)] = static_cast<float>(a(r, c));
      inv_allocation_[static_cast<size_t>(r)][static_cast<size_t>(c)] = static_cast<float>(inv(r, c));
    }
  const float hover_rotor = airframe.mass_kg * airframe.gravity_m_s2 / 4.0f;
  const float hover_rpm = std::sqrt(hover_rotor / airframe.thrust_coefficient);
  rpm_.fill(spun_up ? hover_rpm : 0.0f);
  for (size_t i = 0; i < 4; ++i) thrust_[i] = airframe.thrust_coefficient * rpm_[i] * rpm_[i];
}

float RealisticPlant::throttleFor(float collective_thrust_n) const {
  return core::thrustToThrottle(params_, collective_thrust_n);  // the map the controller's model has
}

void RealisticPlant::mix(float throttle, Vec3 torque) {
  // Per-rotor thrust changes for the torque, as motor-command changes linearised at the collective
  // (df/du = 2 kf rpm (rpm_max - rpm_min)): the mixer works on motor commands, as on the x500.
  const float range = airframe_.rpm_max - airframe_.rpm_min;
  const float rpm_c = airframe_.rpm_min + range * throttle;
  const float gain = std::max(2.0f * airframe_.thrust_coefficient * rpm_c * range, 1e-6f);
  std::array<float, 4> delta{};
  const float wrench[3] = {torque.x, torque.y, torque.z};
  for (size_t i = 0; i < 4; ++i) {
    float df = 0.0f;
    for (size_t c = 0; c < 3; ++c) df += inv_allocation_[i][c] * wrench[c];
    delta[i] = df / gain;
  }
  // Desaturation: motors below 0 lift all of them; motors above 1 scale roll, pitch and yaw down.
  const float lo = *std::min_element(delta.begin(), delta.end());
  if (throttle + lo < 0.0f) throttle = -lo;
  const float hi = *std::max_element(delta.begin(), delta.end());
  if (throttle + hi > 1.0f) {
    throttle = std::min(throttle, 1.0f);
    const float scale = hi > 0.0f ? (1.0f - throttle) / hi : 0.0f;
    for (float& d : delta) d *= scale;
  }
  for (size_t i = 0; i < 4; ++i) motor_[i] = std::clamp(throttle + delta[i], 0.0f, 1.0f);
}

void RealisticPlant::substep(const core::Control& command, float h) {
  // The on-board rate controller: PD on the rate error, backward-difference derivative.
  const Vec3 error = command.body_rate - state_.body_rate;
  const Vec3 error_rate = has_last_error_ ? (1.0f / h) * (error - last_rate_error_) : Vec3{};
  last_rate_error_ = error;
  has_last_error_ = true;
  const Vec3 torque = core::hadamard(airframe_.inertia_kg_m2, core::hadamard(airframe_.rate_kp, error) +
                                                                  core::hadamard(airframe_.rate_kd, error_rate));
  mix(throttleFor(command.thrust), torque);

  // Thrust from the rotor speeds, held over the step; RK4 with drag.
  float wrench[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (size_t i = 0; i < 4; ++i) {
    thrust_[i] = airframe_.thrust_coefficient * rpm_[i] * rpm_[i];
    for (size_t r = 0; r < 4; ++r) wrench[r] += allocation_[r][i] * thrust_[i];
  }
  const Vec3 tau{wrench[0], wrench[1], wrench[2]};
  const float thrust = wrench[3];
  const Vec3 air = wind_ ? wind_(time_s_) : Vec3{};
  const float drag = airframe_.drag_coefficient;
  const float half = 0.5f * h;
  const auto k1 = derivativeWithDrag(body_, drag, state_, thrust, tau, air);
  const auto k2 = derivativeWithDrag(body_, drag, core::advance(state_, k1, half), thrust, tau, air);
  const auto k3 = derivativeWithDrag(body_, drag, core::advance(state_, k2, half), thrust, tau, air);
  const auto k4 = derivativeWithDrag(body_, drag, core::advance(state_, k3, h), thrust, tau, air);
  state_ = core::rk4Combine(state_, k1, k2, k3, k4, h);

  // The motors follow their commands with a first-order lag, after the step.
  const float keep = std::exp(-h / airframe_.motor_time_constant_s);
  const float range = airframe_.rpm_max - airframe_.rpm_min;
  for (size_t i = 0; i < 4; ++i) rpm_[i] = keep * rpm_[i] + (1.0f - keep) * (airframe_.rpm_min + range * motor_[i]);
  time_s_ += h;
}

void RealisticPlant::step(const core::Control& command, float dt) {
  const int n = std::max(1, static_cast<int>(std::ceil(dt * airframe_.plant_rate_hz - 1e-4f)));
  const float h = dt / static_cast<float>(n);
  for (int i = 0; i < n; ++i) substep(command, h);
}

}  // namespace mppi::sim
