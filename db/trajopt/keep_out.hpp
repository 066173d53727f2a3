#pragma once
// An obstacle as a smooth constraint of the time-optimal solver: g(p) = ||D (p - c)||_q >= 1.
// D holds the inverse semi-axes of the region kept out. Sphere: q = 2 and D = I / r. Cylinder:
// q = 2 and D = diag(1, 1, 0) / r, a column over all heights (the tracks' pillars stand on the
// ground and reach above the flight; the solver then never flies over one, which is
// conservative). Box: q = 8 and D = diag(1 / a_i) with a_i = 3^(1/8) (half size_i): the q-norm
// ball that contains the box (its corners are at ||.||_8 = 1); it keeps out up to 15 % more
// than the box near its faces' middles and none of the box itself. A norm, not its q-th power,
// so that far from the obstacle the gradient stays of order 1/radius and IPOPT's scaling of
// the row is the same wherever the flight starts.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/obstacle_cost.hpp"

namespace mppi::trajopt {

struct KeepOut {
  std::array<double, 3> center{};
  std::array<double, 3> inverse_axes{};  ///< D's diagonal; 0 for a cylinder's z
  int exponent = 2;                      ///< q, even
};

/// The region an obstacle keeps the flight out of, grown by `clearance_m` (radius and half sizes).
inline KeepOut keepOutOf(const core::Obstacle& o, double clearance_m) {
  KeepOut k;
  k.center = {o.center.x, o.center.y, o.center.z};
  switch (o.shape) {
    case core::ObstacleShape::kSphere:
      k.inverse_axes.fill(1.0 / (o.radius + clearance_m));
      break;
    case core::ObstacleShape::kCylinder:
      k.inverse_axes = {1.0 / (o.radius + clearance_m), 1.0 / (o.radius + clearance_m), 0.0};
      k.center[2] = 0.0;
      break;
    case core::ObstacleShape::kBox: {
      k.exponent = 8;
      const double grow = std::pow(3.0, 1.0 / 8.0);
      k.inverse_axes = {1.0 / (grow * (o.half_size.x + clearance_m)), 1.0 / (grow * (o.half_size.y + clearance_m)),
                        1.0 / (grow * (o.half_size.z + clearance_m))};
      break;
    }
  }
  return k;
}

/// Empty when every obstacle has a positive finite size, else a message naming it.
inline std::string validateObstacles(const std::vector<core::Obstacle>& obstacles) {
  for (size_t i = 0; i < obstacles.size(); ++i) {
    const core::Obstacle& o = obstacles[i];
    const bool box = o.shape == core::ObstacleShape::kBox;
    const float smallest = box ? std::fmin(o.half_size.x, std::fmin(o.half_size.y, o.half_size.z)) : o.radius;
    if (!(smallest > 0.0f) || !std::isfinite(smallest) || !std::isfinite(o.center.x) || !std::isfinite(o.center.y) ||
        !std::isfinite(o.center.z))
      return "obstacles[" + std::to_string(i) + "] needs a finite centre and a positive size";
  }
  return {};
}

/// g(p), and when `gradient` is given its gradient (3) and, with `hessian`, its Hessian (3 x 3,
/// row-major). With y = D (p - c) and even q: dg/dy_i = y_i^(q-1) / g^(q-1),
/// d2g/dy_i dy_j = (q - 1) (y_i^(q-2) delta_ij / g^(q-1) - y_i^(q-1) y_j^(q-1) / g^(2q-1)).
inline double keepOutValue(const KeepOut& k, const double* p, double* gradient = nullptr, double* hessian = nullptr) {
  const int q = k.exponent;
  double y[3], sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    y[i] = k.inverse_axes[i] * (p[i] - k.center[i]);
    sum += std::pow(y[i], q);
  }
  const double g = std::pow(sum, 1.0 / q);
  if (gradient == nullptr) return g;
  const double gs = std::fmax(g, 1e-12);  // the centre itself: no direction (the guess keeps out of it)
  double first[3];
  for (int i = 0; i < 3; ++i) {
    first[i] = std::pow(y[i], q - 1) / std::pow(gs, q - 1);
    gradient[i] = k.inverse_axes[i] * first[i];
  }
  if (hessian == nullptr) return g;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double diagonal = i == j ? std::pow(y[i], q - 2) / std::pow(gs, q - 1) : 0.0;
      const double d2 = (q - 1) * (diagonal - first[i] * first[j] / gs);
      hessian[i * 3 + j] = k.inverse_axes[i] * k.inverse_axes[j] * d2;
    }
  return g;
}

}  // namespace mppi::trajopt
