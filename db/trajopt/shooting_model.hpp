#pragma once
// The two models the time-optimal solver shoots with. Each is one interval of a multiple-shooting
// grid, x_{k+1} = F(x_k, u_k, h), written as a template on the scalar so that the automatic
// differentiation in interval_derivatives.hpp gets exact Jacobians and Hessians from it.
//  - QuadrotorInterval: the full model, 13 states (p, q, v, omega), 4 rotor thrusts as inputs,
//    one RK4 step of core/dynamics.hpp with the Eq. 2.12 allocation: the physics MPPI flies.
//  - PointMassInterval: the relaxation |p'' + g e_z| <= A used for the initial guess, 6 states
//    (p, v), the specific thrust vector f (p'' = f - g e_z) held over the interval, integrated
//    exactly; one path constraint |f|^2 - A^2 <= 0 per interval.
#include <array>

#include "core/dynamics.hpp"

namespace mppi::trajopt {

struct QuadrotorInterval {
  static constexpr int kStates = core::kStateDim;
  static constexpr int kInputs = core::kRotorCount;
  static constexpr int kPathConstraints = 0;
  static constexpr int kPosition = 0;  ///< index of p in the state
  static constexpr int kVelocity = 7;  ///< index of v in the state

  /// Variables (of z = x, u, h) that F is not affine in: q, omega, the rotors and h. Position
  /// and velocity enter affinely: p' = p + h v + h^2 (...) and no other output sees them.
  static constexpr std::array<int, 12> kCurved = {3, 4, 5, 6, 10, 11, 12, 13, 14, 15, 16, 17};

  core::DroneModel model;

  /// The only second derivatives that involve an affine variable: d^2 p'_i / (dv_i dh) = 1.
  void addAffineCrossTerms(const double*, const double* weight, double* hess) const {
    constexpr int kVars = kStates + kInputs + 1, kH = kVars - 1;
    for (int i = 0; i < 3; ++i) {
      hess[(kVelocity + i) * kVars + kH] += weight[kPosition + i];
      hess[kH * kVars + kVelocity + i] += weight[kPosition + i];
    }
  }

  template <class T>
  void step(const T* x, const T* u, const T& h, T* out) const {
    const core::WrenchT<T> w = core::rotorWrench(model, u);
    core::stateToArray(core::rk4Step(model, core::stateFromArray(x), w.thrust, w.torque, h), out);
  }
  template <class T>
  void pathConstraints(const T*, T*) const {}
};

struct PointMassInterval {
  static constexpr int kStates = 6;
  static constexpr int kInputs = 3;
  static constexpr int kPathConstraints = 1;
  static constexpr int kPosition = 0;
  static constexpr int kVelocity = 3;

  static constexpr std::array<int, 10> kCurved = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};  ///< all (small)

  double max_specific_thrust = 0.0;  ///< A = 4 T_max / m
  double gravity = 9.81;

  void addAffineCrossTerms(const double*, const double*, double*) const {}

  template <class T>
  void step(const T* x, const T* u, const T& h, T* out) const {
    const T acc[3] = {u[0], u[1], u[2] - T(gravity)};
    for (int i = 0; i < 3; ++i) {
      out[i] = x[i] + h * x[3 + i] + T(0.5) * h * h * acc[i];
      out[3 + i] = x[3 + i] + h * acc[i];
    }
  }
  template <class T>
  void pathConstraints(const T* u, T* out) const {
    out[0] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2] - T(max_specific_thrust * max_specific_thrust);
  }
};

}  // namespace mppi::trajopt
