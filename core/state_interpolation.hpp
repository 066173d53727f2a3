#pragma once
// A state between two samples (host code): positions, velocities and rates linearly, the
// attitude by slerp (a linear blend of quaternions leaves non-unit ones between samples, thesis
// 4.2.2). Shared by the database's resampling and the primitive reference's time lookup.
#include <cmath>

#include "core/state.hpp"

namespace mppi::core {

/// Spherical interpolation the shorter way round; a normalised lerp where the two are so close
/// that slerp's division would lose precision.
inline Quat slerp(Quat a, Quat b, float t) {
  float d = dot(a, b);
  if (d < 0.0f) {
    b = -1.0f * b;
    d = -d;
  }
  if (d > 0.9995f) return normalized((1.0f - t) * a + t * b);
  const float theta = std::acos(d);
  const float s = std::sin(theta);
  return (std::sin((1.0f - t) * theta) / s) * a + (std::sin(t * theta) / s) * b;
}

/// The state a fraction `f` in [0, 1] of the way from `a` to `b`.
inline State interpolateState(const State& a, const State& b, float f) {
  State s;
  s.position = a.position + f * (b.position - a.position);
  s.orientation = slerp(a.orientation, b.orientation, f);
  s.velocity = a.velocity + f * (b.velocity - a.velocity);
  s.body_rate = a.body_rate + f * (b.body_rate - a.body_rate);
  return s;
}

}  // namespace mppi::core
