#pragma once
// The quadrotor model of thesis Section 2.2: body-rate input path (Eq. 2.14-2.19) and the
// rigid-body dynamics (Eq. 2.10), integrated with RK4. Written once for CPU and GPU, and templated
// on the scalar so that the time-optimal solver differentiates the very same functions.
#include "core/drone_model.hpp"

namespace mppi::core {

/// Collective thrust and body torque.
template <class T>
struct WrenchT {
  T thrust = T(0);
  Vec3T<T> torque;
};

/// Eq. 2.12: [F_t, tau] = Gamma T for rotor thrusts T (the solver's inputs; the clipped rotors
/// of a rate command below).
template <class T>
MPPI_HD WrenchT<T> rotorWrench(const DroneModel& m, const T* rotor) {
  T sum[4] = {T(0), T(0), T(0), T(0)};
  for (int r = 0; r < 4; ++r)
    for (int i = 0; i < kRotorCount; ++i) sum[r] += T(m.allocation[r][i]) * rotor[i];
  WrenchT<T> out;
  out.thrust = sum[0];
  out.torque = {sum[1], sum[2], sum[3]};
  return out;
}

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
  for (int i = 0; i < kRotorCount; ++i) {
    float t = 0.0f;
    for (int c = 0; c < 4; ++c) t += m.inv_allocation[i][c] * wrench[c];  // Eq. 2.16
    out.rotor[i] = clampf(t, m.rotor_min, m.rotor_max);                   // Eq. 2.17
  }
  const WrenchT<float> clipped = rotorWrench(m, out.rotor);               // Gamma T_clip
  out.thrust = clipped.thrust;
  out.torque = clipped.torque;
  return out;
}

/// Eq. 2.18-2.19: the body rate the clipped rotors reach after dt (reporting and tests only;
/// the rollout integrates the clipped torque through Eq. 2.10 instead).
MPPI_HD Vec3 feasibleBodyRate(const DroneModel& m, const State& x, const FeasibleInput& in, float dt) {
  const Vec3 w = x.body_rate;
  const Vec3 acc = hadamard(m.inv_inertia, in.torque - cross(w, hadamard(m.inertia, w)));
  return w + dt * acc;
}

template <class T>
struct StateDerivativeT {
  Vec3T<T> position;
  QuatT<T> orientation;
  Vec3T<T> velocity;
  Vec3T<T> body_rate;
};

/// Eq. 2.10 for constant collective thrust and body torque.
template <class T>
MPPI_HD StateDerivativeT<T> derivative(const DroneModel& m, const StateT<T>& x, const T& thrust,
                                       const Vec3T<T>& torque) {
  StateDerivativeT<T> d;
  d.position = x.velocity;
  const QuatT<T> omega{T(0), x.body_rate.x, x.body_rate.y, x.body_rate.z};
  d.orientation = T(0.5) * multiply(x.orientation, omega);
  d.velocity = (thrust * T(m.inv_mass)) * bodyZAxis(x.orientation) + Vec3T<T>{T(0), T(0), T(-m.gravity)};
  const Vec3T<T>& w = x.body_rate;
  const Vec3T<T> inertia = castVec<T>(m.inertia);
  d.body_rate = hadamard(castVec<T>(m.inv_inertia), torque - cross(w, hadamard(inertia, w)));
  return d;
}

template <class T>
MPPI_HD StateT<T> advance(const StateT<T>& x, const StateDerivativeT<T>& d, const T& h) {
  return {x.position + h * d.position, x.orientation + h * d.orientation,
          x.velocity + h * d.velocity, x.body_rate + h * d.body_rate};
}

/// RK4's weighted sum of the four stage derivatives over dt; the quaternion is renormalized.
template <class T>
MPPI_HD StateT<T> rk4Combine(const StateT<T>& x, const StateDerivativeT<T>& k1, const StateDerivativeT<T>& k2,
                             const StateDerivativeT<T>& k3, const StateDerivativeT<T>& k4, const T& dt) {
  const T s = dt / T(6);
  StateT<T> out;
  out.position = x.position + s * (k1.position + T(2) * (k2.position + k3.position) + k4.position);
  out.orientation = normalized(
      x.orientation +
      s * (k1.orientation + T(2) * (k2.orientation + k3.orientation) + k4.orientation));
  out.velocity = x.velocity + s * (k1.velocity + T(2) * (k2.velocity + k3.velocity) + k4.velocity);
  out.body_rate =
      x.body_rate + s * (k1.body_rate + T(2) * (k2.body_rate + k3.body_rate) + k4.body_rate);
  return out;
}

/// Classic RK4 over dt with the input held.
template <class T>
MPPI_HD StateT<T> rk4Step(const DroneModel& m, const StateT<T>& x, const T& thrust, const Vec3T<T>& torque,
                          const T& dt) {
  const T half = T(0.5) * dt;
  const StateDerivativeT<T> k1 = derivative(m, x, thrust, torque);
  const StateDerivativeT<T> k2 = derivative(m, advance(x, k1, half), thrust, torque);
  const StateDerivativeT<T> k3 = derivative(m, advance(x, k2, half), thrust, torque);
  const StateDerivativeT<T> k4 = derivative(m, advance(x, k3, dt), thrust, torque);
  return rk4Combine(x, k1, k2, k3, k4, dt);
}

/// `dt` of motion under a command: through the rotor limits, with the torque Eq. 2.14 asks for to
/// reach the commanded rates within `rate_response_s`, then RK4 over `dt` with it held.
MPPI_HD State step(const DroneModel& m, const State& x, const Control& u, float dt, float rate_response_s) {
  const FeasibleInput in = feasibleInput(m, x, u, rate_response_s);
  return rk4Step<float>(m, x, in.thrust, in.torque, dt);
}

/// One control period: the command goes through the rotor limits, then the body moves (the rates
/// aimed at within the step itself, as the rollouts and the ideal plant take it).
MPPI_HD State step(const DroneModel& m, const State& x, const Control& u, float dt) { return step(m, x, u, dt, dt); }

}  // namespace mppi::core
