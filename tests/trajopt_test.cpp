// Time-optimal solver (issue 5): exact derivatives against finite differences, the bang-bang
// structure of a straight vertical move, the point-mass bound on random problems, the checks,
// and the split-S reference (TimeOptimalSlow.*, labelled slow).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "db/trajopt/interval_derivatives.hpp"
#include "db/trajopt/point_mass_bound.hpp"
#include "db/primitive_generator.hpp"
#include "db/trajopt/solution_checks.hpp"
#include "db/trajopt/split_s_track.hpp"

using namespace mppi;

namespace {

/// A random but physical interval point: unit quaternion, rates and rotors within limits.
template <class Model>
std::vector<double> randomPoint(std::mt19937& rng, bool quadrotor) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> z(trajopt::IntervalDerivatives<Model>::kVars);
  for (double& v : z) v = 3.0 * u(rng);
  if (quadrotor) {
    double n = 0;
    for (int i = 3; i < 7; ++i) n += z[i] * z[i];
    for (int i = 3; i < 7; ++i) z[i] /= std::sqrt(n);
    for (int i = 13; i < 17; ++i) z[i] = 3.5 + 3.0 * u(rng);
  }
  z.back() = 0.02 + 0.02 * (u(rng) + 1.0);
  return z;
}

template <class Model>
void expectDerivativesMatchFiniteDifferences(const Model& model, bool quadrotor) {
  using D = trajopt::IntervalDerivatives<Model>;
  constexpr int kX = Model::kStates, kV = D::kVars;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const std::vector<double> z = randomPoint<Model>(rng, quadrotor);
    std::vector<double> weight(kX);
    for (double& w : weight) w = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
    std::vector<double> next(kX), jac(kX * kV), hess(kV * kV), next_ref(kX);
    D::jacobian(model, z.data(), next.data(), jac.data());
    D::value(model, z.data(), next_ref.data());
    for (int r = 0; r < kX; ++r) EXPECT_NEAR(next[r], next_ref[r], 1e-12);
    D::weightedHessian(model, z.data(), weight.data(), hess.data());
    // Central differences of F (Jacobian) and of the AD Jacobian contracted with the weights
    // (Hessian), step 1e-6: errors ~1e-9 relative to the entries.
    const double eps = 1e-6;
    for (int c = 0; c < kV; ++c) {
      std::vector<double> zp = z, zm = z;
      zp[c] += eps;
      zm[c] -= eps;
      std::vector<double> fp(kX), fm(kX), jp(kX * kV), jm(kX * kV);
      D::jacobian(model, zp.data(), fp.data(), jp.data());
      D::jacobian(model, zm.data(), fm.data(), jm.data());
      for (int r = 0; r < kX; ++r) {
        const double fd = (fp[r] - fm[r]) / (2 * eps);
        EXPECT_NEAR(jac[r * kV + c], fd, 1e-6 * (1.0 + std::abs(fd))) << "dF" << r << "/dz" << c;
      }
      for (int a = 0; a < kV; ++a) {
        double gp = 0, gm = 0;
        for (int r = 0; r < kX; ++r) gp += weight[r] * jp[r * kV + a], gm += weight[r] * jm[r * kV + a];
        const double fd = (gp - gm) / (2 * eps);
        EXPECT_NEAR(hess[a * kV + c], fd, 1e-5 * (1.0 + std::abs(fd))) << "H(" << a << "," << c << ")";
      }
    }
    for (int a = 0; a < kV; ++a)
      for (int b = 0; b < kV; ++b) EXPECT_NEAR(hess[a * kV + b], hess[b * kV + a], 1e-12 * (1.0 + std::abs(hess[a * kV + b])));
  }
}

trajopt::TimeOptimalProblem verticalMove(double height) {
  trajopt::TimeOptimalProblem p;
  p.drone = *core::findDronePreset("thesis-sim");
  p.waypoints = {{0.0, 0.0, height}};
  p.tolerance_m = 0.05;
  p.end_velocity = trajopt::Vec3d{0.0, 0.0, 0.0};
  return p;
}

}  // namespace

TEST(TimeOptimalDerivatives, QuadrotorJacobianAndHessianMatchFiniteDifferences) {
  expectDerivativesMatchFiniteDifferences(trajopt::QuadrotorInterval{core::makeDroneModel(*core::findDronePreset("thesis-sim"))},
                                          true);
}

TEST(TimeOptimalDerivatives, PointMassJacobianAndHessianMatchFiniteDifferences) {
  expectDerivativesMatchFiniteDifferences(trajopt::PointMassInterval{32.0, 9.81}, false);
}

TEST(TimeOptimalSolver, StraightVerticalClimbWithFreeEndIsFullThrust) {
  // Up by D - tol with a free end: every rotor at T_max, level, t = sqrt(2 (D - tol) / (A - g)).
  trajopt::TimeOptimalProblem p = verticalMove(2.0);
  p.end_velocity.reset();
  trajopt::SolverOptions o;
  o.nodes_per_segment = 20;
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(s.converged) << s.message;
  const core::DroneModel m = trajopt::solverModel(p);
  const double analytic = std::sqrt(2.0 * (2.0 - p.tolerance_m) / (m.thrust_max / m.mass - m.gravity));
  EXPECT_NEAR(s.total_time_s, analytic, 1e-4);
  for (const trajopt::Rotors& u : s.rotor_thrusts)
    for (double t : u) EXPECT_NEAR(t, m.rotor_max, 1e-4);
  for (const trajopt::Stated& x : s.states) EXPECT_NEAR(std::abs(x.orientation.w), 1.0, 1e-6);
}

TEST(TimeOptimalSolver, StraightVerticalMoveRestToRestIsBangBang) {
  // Rest to rest up by D - tol: full thrust (a+ = A - g), then free fall (T_min = 0, a- = g);
  // t = sqrt(2 D (a+ + a-) / (a+ a-)). The body rates are held to 0.5 rad/s here: with the
  // preset's 15 rad/s the optimum flips and brakes with its rotors (0.53 s instead of 0.76 s),
  // which is faster and no longer the textbook structure.
  trajopt::TimeOptimalProblem p = verticalMove(2.0);
  p.drone.body_rate_xy_max_rad_s = 0.5f;
  trajopt::SolverOptions o;
  o.nodes_per_segment = 40;
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(s.converged) << s.message;
  const core::DroneModel m = trajopt::solverModel(p);
  const double a_plus = m.thrust_max / m.mass - m.gravity, a_minus = m.gravity;
  const double d = 2.0 - p.tolerance_m;
  const double analytic = std::sqrt(2.0 * d * (a_plus + a_minus) / (a_plus * a_minus));
  EXPECT_GE(s.total_time_s, analytic - 1e-4);  // no discrete trajectory beats the continuous optimum
  EXPECT_LE(s.total_time_s, analytic * 1.01);  // and the switch costs at most a fraction of a node
  // Structure: rotors at T_max before the switch (t < t_s - dt), at T_min after (t > t_s + dt).
  const double t_switch = analytic * a_minus / (a_plus + a_minus);
  const double dt = s.segment_steps[0];
  for (size_t k = 0; k < s.rotor_thrusts.size(); ++k) {
    for (double t : s.rotor_thrusts[k]) {
      if (s.times[k + 1] < t_switch - dt) {
        EXPECT_NEAR(t, m.rotor_max, 1e-3) << "k " << k;
      }
      if (s.times[k] > t_switch + dt) {
        EXPECT_NEAR(t, m.rotor_min, 1e-3) << "k " << k;
      }
    }
  }
  EXPECT_TRUE(trajopt::checkSolution(p, s).passed) << trajopt::checkSolution(p, s).summary();
}

TEST(TimeOptimalSolver, NeverBelowThePointMassBoundAndPassesEveryCheck) {
  db::GeneratorParams gen;
  gen.solver.nodes_per_segment = 12;
  const core::DroneParameters drone = *core::findDronePreset("thesis-sim");
  for (std::uint64_t seed = 100; seed < 106; ++seed) {
    trajopt::TimeOptimalProblem p = db::trackProblem(drone, seed, gen);
    if (seed % 2 == 0) p.end_velocity = trajopt::Vec3d{0.0, 0.0, 0.0};
    const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, gen.solver);
    const trajopt::SolutionReport r = trajopt::checkSolution(p, s);
    EXPECT_TRUE(r.passed) << "seed " << seed << ": " << r.summary();
    ASSERT_TRUE(r.bound_applies);
    EXPECT_GT(r.lower_bound_s, 0.0);
    EXPECT_GE(s.total_time_s, r.lower_bound_s) << "seed " << seed;
    EXPECT_LT(r.max_interval_defect, 1e-5) << "seed " << seed;
    EXPECT_LT(r.max_state_defect, 1e-2) << "seed " << seed;  // open loop over ~4 s
  }
}

TEST(TimeOptimalSolver, EndAttitudeAndVelocityOptionsAreHonoured) {
  trajopt::TimeOptimalProblem p = verticalMove(1.5);
  p.waypoints = {{2.0, 0.0, 1.0}};
  p.end_velocity = trajopt::Vec3d{1.0, 0.0, 0.0};
  p.end_attitude = trajopt::Quatd{1.0, 0.0, 0.0, 0.0};
  trajopt::SolverOptions o;
  o.nodes_per_segment = 20;
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(s.converged) << s.message;
  EXPECT_NEAR(s.states.back().velocity.x, 1.0, 1e-6);
  EXPECT_NEAR(s.states.back().orientation.w, 1.0, 1e-6);
  EXPECT_TRUE(trajopt::checkSolution(p, s).passed);
}

TEST(TimeOptimalSolver, RejectsBadProblemsWithTheField) {
  trajopt::TimeOptimalProblem p = verticalMove(1.0);
  p.tolerance_m = 0.0;
  EXPECT_THROW(trajopt::solveTimeOptimal(p), std::invalid_argument);
  p = verticalMove(1.0);
  p.waypoints.clear();
  EXPECT_NE(trajopt::validateProblem(p, {}).find("waypoints"), std::string::npos);
  p = verticalMove(1.0);
  p.drone.rotor_thrust_max_n = 1.0f;  // 4 N cannot lift 0.85 kg
  EXPECT_NE(trajopt::validateProblem(p, {}).find("lift"), std::string::npos);
}

TEST(TimeOptimalChecks, CatchTamperedSolutions) {
  const trajopt::TimeOptimalProblem p = verticalMove(2.0);
  trajopt::SolverOptions o;
  o.nodes_per_segment = 10;
  const trajopt::TimeOptimalSolution good = trajopt::solveTimeOptimal(p, o);
  ASSERT_TRUE(trajopt::checkSolution(p, good).passed);
  trajopt::TimeOptimalSolution bad = good;
  bad.rotor_thrusts[3][1] += 0.5;  // over T_max and no longer what the states did
  const trajopt::SolutionReport r = trajopt::checkSolution(p, bad);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.summary().find("rotor thrust"), std::string::npos);
  EXPECT_NE(r.summary().find("re-simulation"), std::string::npos);
  bad = good;
  bad.states.back().position.z -= 1.0;  // misses the waypoint
  EXPECT_NE(trajopt::checkSolution(p, bad).summary().find("waypoint"), std::string::npos);
}

TEST(TimeOptimalGenerator, PrimitiveStartsAtTheStateClosestToW1) {
  db::GeneratorParams gen;
  gen.solver.nodes_per_segment = 12;
  const core::DroneParameters drone = *core::findDronePreset("thesis-sim");
  const trajopt::TimeOptimalProblem p = db::trackProblem(drone, 3, gen);
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, gen.solver);
  ASSERT_TRUE(s.converged);
  const db::RawPrimitive raw = db::primitiveFromSolution("thesis-sim", p, s, {});
  ASSERT_GE(raw.primitive.states.size(), 2u);
  EXPECT_DOUBLE_EQ(raw.times.front(), 0.0);
  const core::Vec3 first = raw.primitive.states.front().position;
  const core::Vec3 w1{float(p.waypoints[0].x), float(p.waypoints[0].y), float(p.waypoints[0].z)};
  EXPECT_LE(core::norm(first - w1), p.tolerance_m + 1e-4);  // the closest node is within tolerance
  for (const trajopt::Stated& x : s.states) {
    const core::Vec3 q{float(x.position.x), float(x.position.y), float(x.position.z)};
    EXPECT_GE(core::norm(q - w1) + 1e-5f, core::norm(first - w1));
  }
}

TEST(TimeOptimalGenerator, LimitMarginKeepsTheFlightInsideTheNarrowedLimits) {
  db::GeneratorParams gen;
  gen.solver.nodes_per_segment = 12;
  const core::DroneParameters full = *core::findDronePreset("mrs-x500");
  const core::DroneParameters kept = db::withLimitMargin(full, 0.7);
  EXPECT_FLOAT_EQ(kept.rotor_thrust_min_n, full.rotor_thrust_min_n);
  EXPECT_FLOAT_EQ(kept.rotor_thrust_max_n,
                  full.rotor_thrust_min_n + 0.7f * (full.rotor_thrust_max_n - full.rotor_thrust_min_n));
  EXPECT_FLOAT_EQ(kept.body_rate_xy_max_rad_s, 0.7f * full.body_rate_xy_max_rad_s);
  EXPECT_FLOAT_EQ(kept.body_rate_z_max_rad_s, 0.7f * full.body_rate_z_max_rad_s);
  const trajopt::TimeOptimalSolution at_limits = trajopt::solveTimeOptimal(db::trackProblem(full, 2, gen), gen.solver);
  const trajopt::TimeOptimalProblem p = db::trackProblem(kept, 2, gen);
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, gen.solver);
  ASSERT_TRUE(at_limits.converged && s.converged);
  EXPECT_TRUE(trajopt::checkSolution(p, s).passed) << trajopt::checkSolution(p, s).summary();
  EXPECT_GT(s.total_time_s, at_limits.total_time_s * 1.05);  // the margin costs time
  for (const auto& rotors : s.rotor_thrusts)
    for (double t : rotors) EXPECT_LE(t, kept.rotor_thrust_max_n + 1e-6);
}

TEST(TimeOptimalSlow, SplitSWithinHalfAPercentOfThePublishedOptimum) {
  const trajopt::TimeOptimalProblem p = trajopt::splitSProblem();
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(p, {});
  ASSERT_TRUE(s.converged) << s.message;
  const trajopt::SolutionReport r = trajopt::checkSolution(p, s);
  EXPECT_TRUE(r.passed) << r.summary();
  EXPECT_LE(s.total_time_s, 17.60 * 1.005);
  EXPECT_GE(s.total_time_s, r.lower_bound_s);
  RecordProperty("split_s_time_s", std::to_string(s.total_time_s));
}
