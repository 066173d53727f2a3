#include "db/trajopt/solution_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/dynamics.hpp"
#include "db/trajopt/keep_out.hpp"
#include "db/trajopt/point_mass_bound.hpp"

namespace mppi::trajopt {
namespace {

template <class T>
double maxDifference(const core::StateT<T>& a, const Stated& b) {
  double va[core::kStateDim], vb[core::kStateDim];
  core::stateToArray(core::castState<double>(a), va);
  core::stateToArray(b, vb);
  double m = 0.0;
  for (int i = 0; i < core::kStateDim; ++i) m = std::max(m, std::abs(va[i] - vb[i]));
  return m;
}

/// Re-simulates the inputs with rk4Step<T>, open loop from the first state (chained) or from
/// every solved state (per interval); the largest deviation from the solved states.
template <class T>
double resimulationDefect(const core::DroneModel& model, const TimeOptimalSolution& s, bool chained) {
  core::StateT<T> x = core::castState<T>(s.states.front());
  double worst = 0.0;
  for (size_t k = 0; k < s.rotor_thrusts.size(); ++k) {
    if (!chained) x = core::castState<T>(s.states[k]);
    T rotors[core::kRotorCount];
    for (int i = 0; i < core::kRotorCount; ++i) rotors[i] = T(s.rotor_thrusts[k][i]);
    const core::WrenchT<T> w = core::rotorWrench(model, rotors);
    x = core::rk4Step(model, x, w.thrust, w.torque, T(s.times[k + 1] - s.times[k]));
    worst = std::max(worst, maxDifference(x, s.states[k + 1]));
  }
  return worst;
}

std::string format(const char* fmt, double a, double b) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

std::string SolutionReport::summary() const {
  if (passed) return "passed";
  std::string out;
  for (const std::string& f : failures) out += (out.empty() ? "" : "; ") + f;
  return out;
}

SolutionReport checkSolution(const TimeOptimalProblem& problem, const TimeOptimalSolution& s,
                             const CheckThresholds& limits) {
  SolutionReport r;
  if (!s.converged) r.failures.push_back("not converged: " + s.message);
  if (s.states.size() < 2 || s.rotor_thrusts.size() + 1 != s.states.size() || s.times.size() != s.states.size()) {
    r.failures.push_back("no trajectory");
    return r;
  }
  const core::DroneModel model = solverModel(problem);

  r.max_interval_defect = resimulationDefect<double>(model, s, false);
  r.max_state_defect = resimulationDefect<double>(model, s, true);
  r.max_state_defect_float = resimulationDefect<float>(model, s, true);
  if (!(r.max_interval_defect <= limits.max_interval_defect))
    r.failures.push_back(format("re-simulation defect %.3g above %.3g", r.max_interval_defect, limits.max_interval_defect));

  for (const Rotors& u : s.rotor_thrusts)
    for (double t : u)
      r.max_rotor_excess_n = std::max({r.max_rotor_excess_n, model.rotor_min - t, t - model.rotor_max});
  if (!(r.max_rotor_excess_n <= limits.limit_slack))
    r.failures.push_back(format("rotor thrust %.3g N beyond its limits (slack %.3g)", r.max_rotor_excess_n, limits.limit_slack));

  for (const Stated& x : s.states) {
    const double excess[3] = {std::abs(x.body_rate.x) - model.rate_xy_max, std::abs(x.body_rate.y) - model.rate_xy_max,
                              std::abs(x.body_rate.z) - model.rate_z_max};
    for (double e : excess) r.max_rate_excess_rad_s = std::max(r.max_rate_excess_rad_s, e);
  }
  if (!(r.max_rate_excess_rad_s <= limits.limit_slack))
    r.failures.push_back(format("body rate %.3g rad/s beyond its limit (slack %.3g)", r.max_rate_excess_rad_s, limits.limit_slack));

  for (size_t i = 0; i < problem.waypoints.size() && i < s.waypoint_nodes.size(); ++i) {
    const double d = core::norm(s.states[s.waypoint_nodes[i]].position - problem.waypoints[i]);
    r.max_waypoint_excess_m = std::max(r.max_waypoint_excess_m, d - problem.tolerance_m);
  }
  if (s.waypoint_nodes.size() != problem.waypoints.size()) r.failures.push_back("waypoint nodes missing");
  if (!(r.max_waypoint_excess_m <= limits.limit_slack))
    r.failures.push_back(format("a waypoint missed by %.3g m beyond the tolerance (slack %.3g)", r.max_waypoint_excess_m,
                                limits.limit_slack));

  for (const core::Obstacle& o : problem.obstacles) {
    const KeepOut k = keepOutOf(o, problem.obstacle_clearance_m);
    for (size_t i = 1; i + 1 < s.states.size(); ++i) {
      const double p[3] = {s.states[i].position.x, s.states[i].position.y, s.states[i].position.z};
      r.max_keep_out_depth = std::max(r.max_keep_out_depth, 1.0 - keepOutValue(k, p));
    }
  }
  if (!(r.max_keep_out_depth <= limits.limit_slack))
    r.failures.push_back(format("a node %.3g deep inside an obstacle's keep-out region (slack %.3g)",
                                r.max_keep_out_depth, limits.limit_slack));

  // The bound assumes a start at rest; it holds for any end velocity (free end: the weaker form).
  const Stated& x0 = problem.start;
  r.bound_applies = core::norm(x0.velocity) < 1e-9;
  if (r.bound_applies) {
    db::PointMassProblem pm;
    pm.start = core::castVec<float>(x0.position);
    for (const Vec3d& w : problem.waypoints) pm.waypoints.push_back(core::castVec<float>(w));
    pm.tolerance_m = float(problem.tolerance_m);
    pm.max_specific_thrust = model.thrust_max * model.inv_mass;
    pm.gravity_m_s2 = model.gravity;
    pm.end_at_rest = problem.end_velocity && core::norm(*problem.end_velocity) < 1e-9;
    r.lower_bound_s = db::pointMassLowerBound(pm);
    if (s.total_time_s < r.lower_bound_s)
      r.failures.push_back(format("time %.4f s below the point-mass lower bound %.4f s", s.total_time_s, r.lower_bound_s));
  }
  r.passed = r.failures.empty();
  return r;
}

}  // namespace mppi::trajopt
