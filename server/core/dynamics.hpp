#pragma once
// The quadrotor model of thesis Section 2.2: body-rate input path (Eq. 2.14-2.19) and the
// rigid-body dynamics (Eq. 2.10), integrated with RK4. Written once for CPU and GPU.
#include "drone_model.hpp"

namespace mppi::core {

/// What the rotors can actually deliver for a command over one step.
struct FeasibleInput {
  float thrust = 0.0f;            ///< F_t = sum of clipped rotor thrusts, Eq. 2.19
  Vec3 torque;                    ///< tau_clip = Gamma T_clip (rows 2-4)
  float rotor[kRotorCount] = {};  ///< T_clip, Eq. 2.17
};

/// Eq. 2.14-2.19: desired rates -> torques -> rotor thrusts -> clip -> feasible thrust/torque.
MPPI_HD FeasibleInput feasibleInput(const DroneModel& m, const State& x, const Control& u, float dt) {
  const Vec3 w = x.body_rate;
  const Vec3 jw = hadamard(m.inertia, w);
  const Vec3 rate_change = (1.0f / dt) * (u.body_rate - w);            // Eq. 2.14
  const Vec3 tau_d = hadamard(m.inertia, rate_change) + cross(w, jw);  // Eq. 2.15
  const float wrench[4] = {u.thrust, tau_d.x, tau_d.y, tau_d.z};
  FeasibleInput out;
  float sum[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int i = 0; i < kRotorCount; ++i) {
    float t = 0.0f;
    for (int c = 0; c < 4; ++c) t += m.inv_allocation[i][c] * wrench[c];  // Eq. 2.16
    t = clampf(t, m.rotor_min, m.rotor_max);                              // Eq. 2.17
    out.rotor[i] = t;
    for (int r = 0; r < 4; ++r) sum[r] += m.allocation[r][i] * t;         // Gamma T_clip
  }
  out.thrust = sum[0];
  out.torque = {sum[1], sum[2], sum[3]};
  return out;
}

/// Eq. 2.18-2.19: the body rate the clipped rotors reach after dt (reporting and tests only;
/// the rollout integrates the clipped torque through Eq. 2.10 instead).
MPPI_HD Vec3 feasibleBodyRate(const DroneModel& m, const State& x, const FeasibleInput& in, float dt) {
  const Vec3 w = x.body_rate;
  const Vec3 acc = hadamard(m.inv_inertia, in.torque - cross(w, hadamard(m.inertia, w)));
  return w + dt * acc;
}

struct StateDerivative {
  Vec3 position;
  Quat orientation;
  Vec3 velocity;
  Vec3 body_rate;
};

/// Eq. 2.10 for constant collective thrust and body torque.
MPPI_HD StateDerivative derivative(const DroneModel& m, const State& x, float thrust, Vec3 torque) {
  StateDerivative d;
  d.position = x.velocity;
  const Quat omega{0.0f, x.body_rate.x, x.body_rate.y, x.body_rate.z};
  d.orientation = 0.5f * multiply(x.orientation, omega);
  d.velocity = (thrust * m.inv_mass) * bodyZAxis(x.orientation) + Vec3{0.0f, 0.0f, -m.gravity};
  const Vec3 w = x.body_rate;
  d.body_rate = hadamard(m.inv_inertia, torque - cross(w, hadamard(m.inertia, w)));
  return d;
}

MPPI_HD State advance(const State& x, const StateDerivative& d, float h) {
  return {x.position + h * d.position, x.orientation + h * d.orientation,
          x.velocity + h * d.velocity, x.body_rate + h * d.body_rate};
}

/// Classic RK4 over dt with the input held; the quaternion is renormalized after the step.
MPPI_HD State rk4Step(const DroneModel& m, const State& x, float thrust, Vec3 torque, float dt) {
  const StateDerivative k1 = derivative(m, x, thrust, torque);
  const StateDerivative k2 = derivative(m, advance(x, k1, 0.5f * dt), thrust, torque);
  const StateDerivative k3 = derivative(m, advance(x, k2, 0.5f * dt), thrust, torque);
  const StateDerivative k4 = derivative(m, advance(x, k3, dt), thrust, torque);
  const float s = dt / 6.0f;
  State out;
  out.position = x.position + s * (k1.position + 2.0f * (k2.position + k3.position) + k4.position);
  out.orientation = normalized(
      x.orientation +
      s * (k1.orientation + 2.0f * (k2.orientation + k3.orientation) + k4.orientation));
  out.velocity = x.velocity + s * (k1.velocity + 2.0f * (k2.velocity + k3.velocity) + k4.velocity);
  out.body_rate =
      x.body_rate + s * (k1.body_rate + 2.0f * (k2.body_rate + k3.body_rate) + k4.body_rate);
  return out;
}

/// One control period: the command goes through the rotor limits, then the body moves.
MPPI_HD State step(const DroneModel& m, const State& x, const Control& u, float dt) {
  const FeasibleInput in = feasibleInput(m, x, u, dt);
  return rk4Step(m, x, in.thrust, in.torque, dt);
}

}  // namespace mppi::core
