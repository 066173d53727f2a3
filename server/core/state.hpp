#pragma once
// The drone state x = (p, q, v, omega) and the MPPI command u = (F_t, omega_d) (Eq. 2.13).
// SI units, world frame ENU (z up), body frame FLU.
#include "vec_math.hpp"

namespace mppi::core {

constexpr int kStateDim = 13;    ///< p(3) q(4) v(3) omega(3)
constexpr int kControlDim = 4;   ///< F_t, omega_d(3)
constexpr int kRotorCount = 4;

template <class T>
struct StateT {
  Vec3T<T> position;     ///< p [m], world
  QuatT<T> orientation;  ///< q, world-from-body, unit
  Vec3T<T> velocity;     ///< v [m/s], world
  Vec3T<T> body_rate;    ///< omega [rad/s], body
};
using State = StateT<float>;

/// Eq. 2.13: collective thrust [N] and desired body rates [rad/s].
struct Control {
  float thrust = 0.0f;
  Vec3 body_rate;
};

MPPI_HD Control operator+(Control a, Control b) {
  return {a.thrust + b.thrust, a.body_rate + b.body_rate};
}
MPPI_HD Control operator-(Control a, Control b) {
  return {a.thrust - b.thrust, a.body_rate - b.body_rate};
}
MPPI_HD Control operator*(float s, Control a) { return {s * a.thrust, s * a.body_rate}; }


}  // namespace mppi::core
