#include "db/trajopt/point_mass_bound.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mppi::db {

double pointMassBoundAlong(const PointMassProblem& p, core::Vec3 e) {
  const double s0 = core::dot(p.start, e);
  double farthest = -INFINITY;
  bool farthest_is_end = false;
  for (size_t i = 0; i < p.waypoints.size(); ++i) {
    const double s = core::dot(p.waypoints[i], e) - p.tolerance_m;
    if (s > farthest) {
      farthest = s;
      farthest_is_end = i + 1 == p.waypoints.size();
    }
  }
  const double d = farthest - s0;
  if (!(d > 0.0)) return 0.0;
  const double a_plus = p.max_specific_thrust - p.gravity_m_s2 * e.z;
  const double a_minus = p.max_specific_thrust + p.gravity_m_s2 * e.z;
  // A turning point unless the flight ends there with its velocity free.
  if (farthest_is_end && !p.end_at_rest) return std::sqrt(2.0 * d / a_plus);
  return std::sqrt(2.0 * d * (a_plus + a_minus) / (a_plus * a_minus));
}

double pointMassLowerBound(const PointMassProblem& p, int directions) {
  if (!(p.max_specific_thrust > p.gravity_m_s2))
    throw std::invalid_argument("point-mass bound: 4 T_max / m must exceed g");
  if (!std::isfinite(p.tolerance_m) || p.tolerance_m < 0.0f) throw std::invalid_argument("point-mass bound: tolerance must be >= 0");
  for (const auto& w : p.waypoints)
    if (!std::isfinite(w.x + w.y + w.z)) throw std::invalid_argument("point-mass bound: waypoints must be finite");
  directions = std::max(directions, 1);
  double best = 0.0;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < directions; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / directions;
    const double r = std::sqrt(1.0 - z * z);
    const double phi = golden * i;
    const core::Vec3 e{static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)};
    best = std::max(best, pointMassBoundAlong(p, e));
  }
  // The directions straight at each waypoint are where single-waypoint bounds peak.
  for (const auto& w : p.waypoints) {
    const core::Vec3 d = w - p.start;
    const float n = core::norm(d);
    if (n > 0.0f) best = std::max(best, pointMassBoundAlong(p, (1.0f / n) * d));
  }
  return best;
}

}  // namespace mppi::db
