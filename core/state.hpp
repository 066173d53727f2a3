#pragma once
// The drone state x = (p, q, v, omega) and the MPPI command u = (F_t, omega_d) (Eq. 2.13).
// SI units, world frame ENU (z up), body frame FLU.
#include <cmath>

#include "core/vec_math.hpp"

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

template <class T, class S>
MPPI_HD StateT<T> castState(const StateT<S>& s) {
  return {castVec<T>(s.position), castQuat<T>(s.orientation), castVec<T>(s.velocity), castVec<T>(s.body_rate)};
}

/// The state as a flat array of kStateDim values (p, q, v, omega), the solver's layout.
template <class T>
MPPI_HD StateT<T> stateFromArray(const T* v) {
  return {{v[0], v[1], v[2]}, {v[3], v[4], v[5], v[6]}, {v[7], v[8], v[9]}, {v[10], v[11], v[12]}};
}
template <class T>
MPPI_HD void stateToArray(const StateT<T>& s, T* v) {
  const T values[kStateDim] = {s.position.x,    s.position.y,    s.position.z,    s.orientation.w, s.orientation.x,
                               s.orientation.y, s.orientation.z, s.velocity.x,    s.velocity.y,    s.velocity.z,
                               s.body_rate.x,   s.body_rate.y,   s.body_rate.z};
  for (int i = 0; i < kStateDim; ++i) v[i] = values[i];
}

/// Every one of the state's kStateDim values finite (a state from outside the rollouts: a stored
/// row, a model's trial step).
inline bool allFinite(const State& s) {
  float v[kStateDim];
  stateToArray(s, v);
  for (const float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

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
