#include "db/trajopt/point_mass_bound.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/synthetic_primitives.hpp"

namespace mppi {
namespace {

db::PointMassProblem thesisDrone() {
  db::PointMassProblem p;
  p.max_specific_thrust = 4.0f * 6.88f / 0.85f;  // Table 5.1
  return p;
}

TEST(PointMassBound, HorizontalRestToRestMatchesTheBangBangTime) {
  auto p = thesisDrone();
  p.waypoints = {{10.0f, 0.0f, 0.0f}};
  const double a = p.max_specific_thrust;
  EXPECT_NEAR(db::pointMassLowerBound(p), 2.0 * std::sqrt(10.0 / a), 1e-4);
}

TEST(PointMassBound, ClimbMatchesTheFormulaAndAFreeEndIsFaster) {
  auto up = thesisDrone();
  up.waypoints = {{0.0f, 0.0f, 10.0f}};
  const double a = up.max_specific_thrust, g = up.gravity_m_s2;
  EXPECT_NEAR(db::pointMassBoundAlong(up, {0.0f, 0.0f, 1.0f}), std::sqrt(2.0 * 10.0 * 2.0 * a / (a * a - g * g)), 1e-4);
  EXPECT_GE(db::pointMassLowerBound(up), db::pointMassBoundAlong(up, {0.0f, 0.0f, 1.0f}) - 1e-9);
  auto free_end = up;
  free_end.end_at_rest = false;  // no need to brake at the end: faster
  EXPECT_LT(db::pointMassLowerBound(free_end), db::pointMassLowerBound(up));
}

TEST(PointMassBound, NeverExceedsAFeasibleFlightOnRandomTracks) {
  // A feasible flight of the relaxed model: straight rest-to-rest legs at |p''| = A - g, which
  // keeps |p'' + g e_z| <= A in any direction.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    auto p = thesisDrone();
    const auto pts = test::randomTrack(rng);
    p.start = pts[0];
    p.waypoints = {pts[1], pts[2], pts[3]};
    p.tolerance_m = trial % 2 ? 0.3f : 0.0f;
    const double a = p.max_specific_thrust - p.gravity_m_s2;
    double feasible = 0.0;
    core::Vec3 last = p.start;
    for (const auto& w : p.waypoints) {
      feasible += 2.0 * std::sqrt(core::norm(w - last) / a);
      last = w;
    }
    const double bound = db::pointMassLowerBound(p);
    EXPECT_LE(bound, feasible) << "trial " << trial;
    EXPECT_GT(bound, 0.0);
  }
}

TEST(PointMassBound, ToleranceNeverRaisesItAndMoreWaypointsNeverLowerIt) {
  auto p = thesisDrone();
  p.waypoints = {{3.0f, 1.0f, 0.5f}, {6.0f, -2.0f, 1.0f}};
  const double base = db::pointMassLowerBound(p);
  p.tolerance_m = 0.5f;
  EXPECT_LE(db::pointMassLowerBound(p), base);
  p.tolerance_m = 0.0f;
  p.waypoints.push_back({-4.0f, 0.0f, 0.0f});
  EXPECT_GE(db::pointMassLowerBound(p), base);
}

TEST(PointMassBound, RejectsADroneThatCannotHover) {
  auto p = thesisDrone();
  p.waypoints = {{1.0f, 0.0f, 0.0f}};
  p.max_specific_thrust = 5.0f;
  EXPECT_THROW(db::pointMassLowerBound(p), std::invalid_argument);
}

}  // namespace
}  // namespace mppi
