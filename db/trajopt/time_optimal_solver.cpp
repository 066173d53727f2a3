#include "db/trajopt/time_optimal_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace mppi::trajopt {
namespace {

constexpr double kUnbounded = 1e19;

const char* statusName(Ipopt::SolverReturn s) {
  switch (s) {
    case Ipopt::SUCCESS: return "Solve_Succeeded";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT: return "Solved_To_Acceptable_Level";
    case Ipopt::MAXITER_EXCEEDED: return "Maximum_Iterations_Exceeded";
    case Ipopt::CPUTIME_EXCEEDED: return "Maximum_CpuTime_Exceeded";
    case Ipopt::LOCAL_INFEASIBILITY: return "Infeasible_Problem_Detected";
    case Ipopt::RESTORATION_FAILURE: return "Restoration_Failed";
    case Ipopt::ERROR_IN_STEP_COMPUTATION: return "Error_In_Step_Computation";
    case Ipopt::DIVERGING_ITERATES: return "Diverging_Iterates";
    case Ipopt::STOP_AT_TINY_STEP: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::INVALID_NUMBER_DETECTED: return "Invalid_Number_Detected";
    default: return "Ipopt_Error";
  }
}

template <class Model>
SolveStage runIpopt(const ShootingSpec<Model>& spec, const SolverOptions& options, std::vector<double>* solution) {
  const auto t0 = std::chrono::steady_clock::now();
  Ipopt::SmartPtr<ShootingNlp<Model>> nlp = new ShootingNlp<Model>(spec);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(options.print_level > 0);
  app->Options()->SetIntegerValue("print_level", options.print_level);
  app->Options()->SetStringValue("sb", "yes");  // no banner
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);
  // Dynamics defects to 1e-8 (IPOPT's default 1e-4 would let a re-simulation drift ~1e-4).
  app->Options()->SetNumericValue("constr_viol_tol", 1e-8);
  app->Options()->SetNumericValue("max_cpu_time", options.max_cpu_seconds);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetStringValue("linear_solver", "mumps");
  SolveStage stage;
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    stage.status = "Ipopt_Initialization_Failed";
    return stage;
  }
  const Ipopt::ApplicationReturnStatus rc = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  stage.status = statusName(nlp->status());
  stage.converged = rc == Ipopt::Solve_Succeeded || rc == Ipopt::Solved_To_Acceptable_Level;
  if (IsValid(app->Statistics())) stage.iterations = app->Statistics()->IterationCount();
  stage.evaluations = nlp->times();
  stage.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  *solution = nlp->solution();
  return stage;
}

std::array<double, 3> toArray(const Vec3d& v) { return {v.x, v.y, v.z}; }

/// Shortest rotation that turns e_z into the unit vector f (yaw zero): the attitude whose thrust
/// points along f.
Quatd attitudeAlong(const Vec3d& f) {
  const double n = std::max(core::norm(f), 1e-9);
  const Vec3d d = (1.0 / n) * f;
  if (d.z < -0.999999) return {0.0, 1.0, 0.0, 0.0};
  return core::normalized(Quatd{1.0 + d.z, -d.y, d.x, 0.0});
}

/// Moves a straight-line guess's node out of every keep-out region, sideways to its segment
/// (`along`: the segment's unit direction): IPOPT cannot push a node out of a region whose
/// constraint has no gradient at it (a pillar's axis on the line), and a node far inside one
/// starts the solve deep in infeasibility. The side is the one the node already leans to,
/// else the left of the segment seen from above.
Vec3d outsideKeepOuts(Vec3d p, const Vec3d& along, const std::vector<KeepOut>& keep_outs) {
  Vec3d side{-along.y, along.x, 0.0};
  if (core::norm(side) < 1e-6) side = {1.0, 0.0, 0.0};  // a vertical segment
  side = (1.0 / core::norm(side)) * side;
  for (const KeepOut& k : keep_outs) {
    const double pos[3] = {p.x, p.y, p.z};
    if (keepOutValue(k, pos) >= 1.1) continue;
    const Vec3d offset = p - Vec3d{k.center[0], k.center[1], p.z};
    const double sign = core::dot(offset, side) < 0.0 ? -1.0 : 1.0;
    for (int step = 1; step <= 400; ++step) {  // 5 cm steps, up to 20 m
      const Vec3d q = p + (sign * 0.05 * step) * side;
      const double qpos[3] = {q.x, q.y, q.z};
      if (keepOutValue(k, qpos) >= 1.1) {
        p = q;
        break;
      }
    }
  }
  return p;
}

}  // namespace

core::DroneModel solverModel(const TimeOptimalProblem& problem) { return core::makeDroneModel(problem.drone); }

std::string validateProblem(const TimeOptimalProblem& p, const SolverOptions& o) {
  if (std::string e = core::validateDroneParameters(p.drone); !e.empty()) return e;
  if (p.waypoints.empty()) return "waypoints: at least one is needed";
  if (!(p.tolerance_m > 0.0) || !std::isfinite(p.tolerance_m)) return "tolerance_m must be positive";
  for (size_t i = 0; i < p.waypoints.size(); ++i) {
    const Vec3d& w = p.waypoints[i];
    if (!std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.z))
      return "waypoints[" + std::to_string(i) + "] is not finite";
  }
  if (4.0 * p.drone.rotor_thrust_max_n <= p.drone.mass_kg * p.drone.gravity_m_s2)
    return "drone: 4 T_max does not lift the mass";
  const double qn = core::dot(p.start.orientation, p.start.orientation);
  if (std::abs(qn - 1.0) > 1e-3) return "start.orientation must be a unit quaternion";
  if (o.nodes_per_segment < 2 || o.nodes_per_segment > 1000) return "nodes_per_segment must be in [2, 1000]";
  if (o.max_iterations < 1) return "max_iterations must be positive";
  if (!(p.obstacle_clearance_m >= 0.0) || !std::isfinite(p.obstacle_clearance_m))
    return "obstacle_clearance_m must be finite and not negative";
  if (std::string e = validateObstacles(p.obstacles); !e.empty()) return e;
  return {};
}

TimeOptimalSolution solveTimeOptimal(const TimeOptimalProblem& problem, const SolverOptions& options) {
  if (const std::string e = validateProblem(problem, options); !e.empty()) throw std::invalid_argument(e);
  const core::DroneModel model = solverModel(problem);
  const int segments = static_cast<int>(problem.waypoints.size());
  const int m = options.nodes_per_segment;
  const int intervals = segments * m;
  const double g = model.gravity;
  const double a_max = model.thrust_max * model.inv_mass;  // A = 4 T_max / m

  // 1. Point-mass relaxation from a straight line: each segment flown at the speed of a
  //    rest-to-rest bang-bang move over its length.
  ShootingSpec<PointMassInterval> pm;
  pm.model = {a_max, g};
  pm.nodes_per_segment = m;
  for (const Vec3d& w : problem.waypoints) pm.waypoints.push_back(toArray(w));
  pm.tolerance = problem.tolerance_m;
  pm.start = {problem.start.position.x, problem.start.position.y, problem.start.position.z,
              problem.start.velocity.x, problem.start.velocity.y, problem.start.velocity.z};
  pm.state_lower.fill(-kUnbounded);
  pm.state_upper.fill(kUnbounded);
  pm.end_lower.fill(-kUnbounded);
  pm.end_upper.fill(kUnbounded);
  if (problem.end_velocity) {
    const std::array<double, 3> v = toArray(*problem.end_velocity);
    for (int j = 0; j < 3; ++j) pm.end_lower[3 + j] = pm.end_upper[3 + j] = v[j];
  }
  pm.input_lower.fill(-a_max);
  pm.input_upper.fill(a_max);
  pm.h_max = 1.0;
  for (const core::Obstacle& o : problem.obstacles) pm.keep_outs.push_back(keepOutOf(o, problem.obstacle_clearance_m));
  const ShootingNlp<PointMassInterval> pm_layout(pm);  // indices only; the guess comes next
  // The straight-line guess, each segment's duration scaled by `pace`.
  auto straightLineGuess = [&](double pace) {
    const ShootingNlp<PointMassInterval>& layout = pm_layout;
    pm.initial_guess.assign(layout.variableCount(), 0.0);
    Vec3d from = problem.start.position;
    for (int s = 0; s < segments; ++s) {
      const Vec3d to = problem.waypoints[s];
      const double length = core::norm(to - from);
      const double duration = pace * std::max(2.0 * std::sqrt(std::max(length, 0.1) / (a_max - g)), 0.05);
      const Vec3d velocity = (1.0 / duration) * (to - from);
      pm.initial_guess[layout.stepIndex(s)] = duration / m;
      for (int i = 0; i <= m; ++i) {
        const int k = s * m + i;
        if (i == 0 && s > 0) continue;  // shared with the previous segment's end
        Vec3d p = from + (static_cast<double>(i) / m) * (to - from);
        if (k > 0 && k < intervals) p = outsideKeepOuts(p, (1.0 / std::max(length, 1e-9)) * (to - from), pm.keep_outs);
        double* x = pm.initial_guess.data() + layout.stateIndex(k);
        x[0] = p.x, x[1] = p.y, x[2] = p.z, x[3] = velocity.x, x[4] = velocity.y, x[5] = velocity.z;
        if (k < intervals) pm.initial_guess[layout.inputIndex(k) + 2] = g;
      }
      from = to;
    }
  };
  TimeOptimalSolution out;
  out.nodes_per_segment = m;
  std::vector<double> pm_x;
  // Around obstacles the relaxation has local optima that one guess can fall into (a pillar of
  // 0.9 m on a straight line: a 2.99 s loop from the usual pace, 1.49 s from 0.7x or 1.4x of it),
  // so it starts from three paces and keeps the fastest; without obstacles one start suffices.
  const std::vector<double> paces =
      problem.obstacles.empty() ? std::vector<double>{1.0} : std::vector<double>{1.0, 0.7, 1.4};
  double pm_wall_s = 0.0, best_time = INFINITY;
  for (const double pace : paces) {
    straightLineGuess(pace);
    std::vector<double> x;
    const SolveStage stage = runIpopt(pm, options, &x);
    pm_wall_s += stage.wall_s;
    if (x.empty()) {
      if (pm_x.empty()) out.point_mass = stage;
      continue;
    }
    double time = 0.0;
    for (int s = 0; s < segments; ++s) time += m * x[pm_layout.stepIndex(s)];
    const bool better = stage.converged && (!out.point_mass.converged || time < best_time);
    if (pm_x.empty() || better) {
      out.point_mass = stage;
      pm_x = std::move(x);
      best_time = time;
    }
  }
  out.point_mass.wall_s = pm_wall_s;  // every start's time
  if (pm_x.empty()) {
    out.message = "point-mass stage failed: " + out.point_mass.status;
    return out;
  }
  for (int s = 0; s < segments; ++s) out.point_mass_time_s += m * pm_x[pm_layout.stepIndex(s)];

  // 2. Full model, initialised from the point mass: attitude along the specific thrust, rotor
  //    thrusts sharing its magnitude, body rates from consecutive attitudes.
  ShootingSpec<QuadrotorInterval> full;
  full.model = {model};
  full.nodes_per_segment = m;
  full.waypoints = pm.waypoints;
  full.tolerance = problem.tolerance_m;
  const Stated& s0 = problem.start;
  core::stateToArray(s0, full.start.data());
  const double rate_limit[3] = {model.rate_xy_max, model.rate_xy_max, model.rate_z_max};
  for (int j = 0; j < core::kStateDim; ++j) {
    full.state_lower[j] = -kUnbounded;
    full.state_upper[j] = kUnbounded;
  }
  for (int j = 3; j < 7; ++j) full.state_lower[j] = -1.0, full.state_upper[j] = 1.0;
  for (int j = 0; j < 3; ++j) full.state_lower[10 + j] = -rate_limit[j], full.state_upper[10 + j] = rate_limit[j];
  full.end_lower = full.state_lower;
  full.end_upper = full.state_upper;
  if (problem.end_velocity) {
    const std::array<double, 3> v = toArray(*problem.end_velocity);
    for (int j = 0; j < 3; ++j) full.end_lower[7 + j] = full.end_upper[7 + j] = v[j];
  }
  if (problem.end_attitude) {
    Quatd q = core::normalized(*problem.end_attitude);
    if (q.w < 0.0) q = -1.0 * q;
    // The vector part pins the rotation; w follows from the unit norm (w >= 0 picks the sign).
    full.end_lower[3] = 0.0;
    full.end_lower[4] = full.end_upper[4] = q.x;
    full.end_lower[5] = full.end_upper[5] = q.y;
    full.end_lower[6] = full.end_upper[6] = q.z;
  }
  full.input_lower.fill(model.rotor_min);
  full.input_upper.fill(model.rotor_max);
  full.h_max = 0.5;
  full.keep_outs = pm.keep_outs;
  ShootingNlp<QuadrotorInterval> layout(full);
  full.initial_guess.assign(layout.variableCount(), 0.0);
  std::vector<Quatd> attitude(intervals + 1);
  for (int k = 0; k <= intervals; ++k) {
    const double* f = pm_x.data() + pm_layout.inputIndex(std::min(k, intervals - 1));
    attitude[k] = k == 0 ? s0.orientation : attitudeAlong({f[0], f[1], f[2]});
  }
  if (problem.end_attitude) attitude[intervals] = core::normalized(*problem.end_attitude);
  for (int k = 0; k <= intervals; ++k) {
    const double* p = pm_x.data() + pm_layout.stateIndex(k);
    double* x = full.initial_guess.data() + layout.stateIndex(k);
    const Quatd& q = attitude[k];
    x[0] = p[0], x[1] = p[1], x[2] = p[2];
    x[3] = q.w, x[4] = q.x, x[5] = q.y, x[6] = q.z;
    x[7] = p[3], x[8] = p[4], x[9] = p[5];
    if (k == 0) {
      for (int j = 10; j < 13; ++j) x[j] = full.start[j];
    } else if (k < intervals) {
      const double h = pm_x[pm_layout.stepIndex(layout.segmentOf(k))];
      const Quatd conj{q.w, -q.x, -q.y, -q.z};
      const Quatd dq = core::multiply(conj, attitude[k + 1]);
      const double sign = dq.w < 0.0 ? -1.0 : 1.0;
      for (int j = 0; j < 3; ++j) {
        const double v = sign * 2.0 / h * (j == 0 ? dq.x : j == 1 ? dq.y : dq.z);
        x[10 + j] = std::clamp(v, -rate_limit[j], rate_limit[j]);
      }
    }
    if (k < intervals) {
      const double* f = pm_x.data() + pm_layout.inputIndex(k);
      const double per_rotor = model.mass * std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) / 4.0;
      for (int j = 0; j < 4; ++j)
        full.initial_guess[layout.inputIndex(k) + j] = std::clamp(per_rotor, double(model.rotor_min), double(model.rotor_max));
    }
  }
  for (int s = 0; s < segments; ++s) full.initial_guess[layout.stepIndex(s)] = pm_x[pm_layout.stepIndex(s)];

  std::vector<double> x;
  out.full_model = runIpopt(full, options, &x);
  if (x.empty()) {
    out.message = "full-model stage failed: " + out.full_model.status;
    return out;
  }
  out.converged = out.full_model.converged;
  if (!out.converged) out.message = "full-model stage did not converge: " + out.full_model.status;
  out.segment_steps.resize(segments);
  for (int s = 0; s < segments; ++s) out.segment_steps[s] = x[layout.stepIndex(s)];
  double t = 0.0;
  for (int k = 0; k <= intervals; ++k) {
    out.states.push_back(core::stateFromArray(x.data() + layout.stateIndex(k)));
    out.times.push_back(t);
    if (k < intervals) {
      const double* u = x.data() + layout.inputIndex(k);
      out.rotor_thrusts.push_back({u[0], u[1], u[2], u[3]});
      t += out.segment_steps[layout.segmentOf(k)];
    }
  }
  out.total_time_s = t;
  for (int s = 0; s < segments; ++s) out.waypoint_nodes.push_back((s + 1) * m);
  return out;
}

}  // namespace mppi::trajopt
