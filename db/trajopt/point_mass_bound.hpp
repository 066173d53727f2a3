#pragma once
// A lower bound on the flight time through waypoints, for checking time-optimal solutions
// (issue 5): relax the quadrotor to a point mass with |p'' + g e_z| <= A = 4 T_max / m. Along a
// unit direction e the acceleration lies in [-a_minus, a_plus] with a_plus = A - g e_z and
// a_minus = A + g e_z (e_z: the z component of e). The farthest point of the flight along e is
// a turning point (velocity along e zero) unless the flight ends there with free velocity, so
// reaching it from rest takes at least
//   rest-to-rest:  t = sqrt(2 D (a_plus + a_minus) / (a_plus a_minus))
//   free end:      t = sqrt(2 D / a_plus),
// with D the distance along e from the start to the farthest waypoint, shortened by the
// tolerance. Every direction gives a valid bound; the largest over many directions is returned.
#include <vector>

#include "core/vec_math.hpp"

namespace mppi::db {

struct PointMassProblem {
  core::Vec3 start;                   ///< at rest
  std::vector<core::Vec3> waypoints;  ///< in order; the last is the end
  float tolerance_m = 0.0f;           ///< each waypoint counts as passed within this distance
  float max_specific_thrust = 0.0f;   ///< A = 4 T_max / m [m/s^2]
  float gravity_m_s2 = 9.81f;
  bool end_at_rest = true;
};

/// The bound [s] over `directions` directions spread evenly on the sphere (a Fibonacci lattice).
/// Throws std::invalid_argument when A <= g (the point mass cannot hover) or inputs are not finite.
double pointMassLowerBound(const PointMassProblem& problem, int directions = 4096);

/// The bound along one unit direction (0 when no waypoint lies ahead along it).
double pointMassBoundAlong(const PointMassProblem& problem, core::Vec3 direction);

}  // namespace mppi::db
