// Obstacles in the time-optimal solver (db/trajopt/keep_out.hpp): the keep-out function's value
// against each shape's exact test, its derivatives against finite differences, and solves
// around a pillar on the straight line and through a slalom of every shape.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "db/trajopt/keep_out.hpp"
#include "db/trajopt/solution_checks.hpp"
#include "db/trajopt/time_optimal_solver.hpp"

using namespace mppi;

namespace {

std::vector<core::Obstacle> everyShape() {
  return {core::Obstacle::cylinder(1.0f, -0.5f, 0.4f), core::Obstacle::sphere({0.5f, 1.0f, 2.0f}, 0.7f),
          core::Obstacle::box({-1.0f, -0.6f, 0.0f}, {0.0f, 0.6f, 3.0f})};
}

trajopt::TimeOptimalProblem throughWaypoints(std::vector<trajopt::Vec3d> waypoints) {
  trajopt::TimeOptimalProblem p;
  p.drone = *core::findDronePreset("thesis-sim");
  p.start.position = {0.0, 0.0, 5.0};
  p.waypoints = std::move(waypoints);
  p.tolerance_m = 0.5;
  return p;
}

/// The smallest keep-out value over the solution's nodes but the start and the end.
double closestApproach(const trajopt::TimeOptimalSolution& s, const trajopt::KeepOut& k) {
  double closest = 1e30;
  for (size_t i = 1; i + 1 < s.states.size(); ++i) {
    const double p[3] = {s.states[i].position.x, s.states[i].position.y, s.states[i].position.z};
    closest = std::min(closest, trajopt::keepOutValue(k, p));
  }
  return closest;
}

}  // namespace

TEST(KeepOut, ContainsEachShapeGrownByTheClearance) {
  // Points just inside each grown shape have g < 1; points just outside a sphere or a column
  // have g > 1 (a box's 8-norm ball reaches beyond its faces, so only its inside is checked).
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  const float clearance = 0.2f;
  for (const core::Obstacle& o : everyShape()) {
    const trajopt::KeepOut k = trajopt::keepOutOf(o, clearance);
    int inside = 0;
    for (int trial = 0; trial < 20000; ++trial) {
      const core::Vec3 p{u(rng), u(rng), 1.5f + u(rng)};
      const double pd[3] = {p.x, p.y, p.z};
      const double g = trajopt::keepOutValue(k, pd);
      if (core::inCollision(o, p, clearance)) {
        ++inside;
        EXPECT_LE(g, 1.0 + 1e-6) << "shape " << static_cast<int>(o.shape);
      } else if (o.shape != core::ObstacleShape::kBox) {
        EXPECT_GE(g, 1.0 - 1e-6) << "shape " << static_cast<int>(o.shape);
      }
    }
    EXPECT_GT(inside, 100) << "the samples must reach into shape " << static_cast<int>(o.shape);
  }
}

TEST(KeepOut, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const double h = 1e-6;
  for (const core::Obstacle& o : everyShape()) {
    const trajopt::KeepOut k = trajopt::keepOutOf(o, 0.2);
    for (int trial = 0; trial < 20; ++trial) {
      double p[3] = {u(rng), u(rng), 1.5 + u(rng)};
      double gradient[3], hessian[9];
      trajopt::keepOutValue(k, p, gradient, hessian);
      for (int i = 0; i < 3; ++i) {
        double plus[3] = {p[0], p[1], p[2]}, minus[3] = {p[0], p[1], p[2]};
        plus[i] += h;
        minus[i] -= h;
        const double numeric = (trajopt::keepOutValue(k, plus) - trajopt::keepOutValue(k, minus)) / (2.0 * h);
        EXPECT_NEAR(gradient[i], numeric, 1e-6 * (1.0 + std::abs(numeric)));
        double gp[3], gm[3];
        trajopt::keepOutValue(k, plus, gp);
        trajopt::keepOutValue(k, minus, gm);
        for (int j = 0; j < 3; ++j) {
          const double numeric2 = (gp[j] - gm[j]) / (2.0 * h);
          EXPECT_NEAR(hessian[j * 3 + i], numeric2, 1e-4 * (1.0 + std::abs(numeric2)))
              << "shape " << static_cast<int>(o.shape) << " d2/dp" << j << "dp" << i;
        }
      }
    }
  }
}

TEST(TimeOptimalObstacles, APillarOnTheLineIsFlownAroundAndCostsTime) {
  // Three waypoints in a straight line along y, a pillar on the line between the first two:
  // the guess's nodes on the pillar's axis have no gradient to leave it by, so this also checks
  // that the guess is moved off the axis.
  trajopt::TimeOptimalProblem p = throughWaypoints({{0.0, 4.0, 5.0}, {0.0, 8.0, 5.0}, {0.0, 12.0, 5.0}});
  trajopt::SolverOptions o;
  o.nodes_per_segment = 20;
  const trajopt::TimeOptimalSolution free = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(free.converged) << free.message;
  p.obstacles = {core::Obstacle::cylinder(0.0f, 6.0f, 0.6f, 0.0f, 10.0f)};
  const trajopt::TimeOptimalSolution around = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(around.converged) << around.message;
  const trajopt::KeepOut k = trajopt::keepOutOf(p.obstacles[0], p.obstacle_clearance_m);
  EXPECT_GE(closestApproach(around, k), 1.0 - 1e-6);
  EXPECT_LT(closestApproach(free, k), 1.0);  // the free flight goes through it
  EXPECT_GT(around.total_time_s, free.total_time_s);
  const trajopt::SolutionReport r = trajopt::checkSolution(p, around);
  EXPECT_TRUE(r.passed) << r.summary();
  // The checks that gate every stored primitive catch a flight through the pillar.
  const trajopt::SolutionReport through = trajopt::checkSolution(p, free);
  EXPECT_FALSE(through.passed);
  EXPECT_NE(through.summary().find("keep-out region"), std::string::npos) << through.summary();
  EXPECT_GT(through.max_keep_out_depth, 0.5);
}

TEST(TimeOptimalObstacles, ASlalomOfEveryShapeKeepsOutOfEach) {
  trajopt::TimeOptimalProblem p = throughWaypoints({{4.0, 1.5, 5.0}, {8.0, -1.5, 5.0}, {12.0, 1.5, 5.0}});
  p.obstacles = {core::Obstacle::cylinder(2.0f, 0.75f, 0.5f, 0.0f, 10.0f),
                 core::Obstacle::sphere({6.0f, 0.0f, 5.0f}, 0.7f),
                 core::Obstacle::box({9.5f, -0.6f, 0.0f}, {10.5f, 0.6f, 10.0f})};
  trajopt::SolverOptions o;
  o.nodes_per_segment = 20;
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(s.converged) << s.message;
  for (const core::Obstacle& obstacle : p.obstacles)
    EXPECT_GE(closestApproach(s, trajopt::keepOutOf(obstacle, p.obstacle_clearance_m)), 1.0 - 1e-6)
        << "shape " << static_cast<int>(obstacle.shape);
  for (size_t i = 1; i + 1 < s.states.size(); ++i) {
    const core::Vec3 at = core::castVec<float>(s.states[i].position);
    for (const core::Obstacle& obstacle : p.obstacles) EXPECT_FALSE(core::inCollision(obstacle, at, 0.0f)) << i;
  }
  EXPECT_TRUE(trajopt::checkSolution(p, s).passed) << trajopt::checkSolution(p, s).summary();
}

TEST(TimeOptimalObstacles, RejectsAnObstacleWithoutSize) {
  trajopt::TimeOptimalProblem p = throughWaypoints({{0.0, 4.0, 5.0}});
  p.obstacles = {core::Obstacle::sphere({0.0f, 2.0f, 5.0f}, 0.0f)};
  EXPECT_NE(trajopt::validateProblem(p, {}).find("obstacles[0]"), std::string::npos);
  p.obstacles.clear();
  p.obstacle_clearance_m = -1.0;
  EXPECT_NE(trajopt::validateProblem(p, {}).find("obstacle_clearance_m"), std::string::npos);
}

TEST(TimeOptimalObstacles, ThePointMassStartsFromSeveralPacesAndKeepsTheFastest) {
  // A 0.9 m pillar (1.1 m with the clearance) on the line, tolerance 0.05 m: from the usual
  // pace alone the relaxation fell into a loop behind the first waypoint (2.99 s); pillars of
  // 0.8 and 1.0 m are flown around in 1.45 and 1.53 s.
  trajopt::TimeOptimalProblem p = throughWaypoints({{0.0, 4.0, 5.0}, {0.0, 8.0, 5.0}, {0.0, 12.0, 5.0}});
  p.tolerance_m = 0.05;
  p.obstacles = {core::Obstacle::cylinder(0.0f, 6.0f, 0.9f, 0.0f, 10.0f)};
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p);
  ASSERT_TRUE(s.converged) << s.message;
  EXPECT_LT(s.total_time_s, 1.6);
  EXPECT_GE(closestApproach(s, trajopt::keepOutOf(p.obstacles[0], p.obstacle_clearance_m)), 1.0 - 1e-6);
}
