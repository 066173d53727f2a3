#pragma once
// Time-optimal flight of the full quadrotor model through an ordered list of waypoints (issue 5,
// thesis Eq. 4.1 in our own formulation; see shooting_nlp.hpp and docs/time-optimal.md).
// Two IPOPT solves: the point-mass relaxation from a straight-line guess, then the full model
// (13 states, 4 rotor thrusts) initialised from the point-mass solution.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/drone_model.hpp"
#include "core/obstacle_cost.hpp"
#include "core/state.hpp"
#include "db/trajopt/shooting_model.hpp"
#include "db/trajopt/shooting_nlp.hpp"

namespace mppi::trajopt {

using Vec3d = core::Vec3T<double>;
using Quatd = core::QuatT<double>;
using Stated = core::StateT<double>;
using Rotors = std::array<double, core::kRotorCount>;

struct TimeOptimalProblem {
  core::DroneParameters drone;         ///< its gravity, rotor limits and body-rate limits apply
  Stated start;                        ///< default: at rest at the origin, level
  std::vector<Vec3d> waypoints;        ///< in order; the last is the end of the flight
  double tolerance_m = 0.3;            ///< every waypoint within this distance (> 0)
  std::optional<Vec3d> end_velocity;   ///< empty: free; {0, 0, 0}: end at rest
  std::optional<Quatd> end_attitude;   ///< empty: free
  /// Kept out of at every node but the start and the end (keep_out.hpp: boxes as their
  /// containing 8-norm ball, cylinders as columns), each grown by the clearance.
  std::vector<core::Obstacle> obstacles;
  double obstacle_clearance_m = 0.2;  ///< the controller's own default (core::ObstacleCostParams)
};

struct SolverOptions {
  int nodes_per_segment = 20;   ///< intervals between consecutive waypoints
  int max_iterations = 3000;
  double tolerance = 1e-7;      ///< IPOPT's tol (scaled KKT error)
  double max_cpu_seconds = 600.0;
  int print_level = 0;          ///< IPOPT's print_level, 0 quiet .. 12
};

struct SolveStage {
  std::string status;  ///< IPOPT's return, e.g. "Solve_Succeeded"
  bool converged = false;
  int iterations = 0;
  double wall_s = 0.0;
  EvaluationTimes evaluations;
};

struct TimeOptimalSolution {
  bool converged = false;          ///< both stages reached IPOPT's tolerance
  std::string message;             ///< why not, when not
  double total_time_s = 0.0;
  int nodes_per_segment = 0;
  std::vector<double> segment_steps;  ///< h_s [s] per segment
  std::vector<double> times;          ///< t_k [s], K + 1 nodes
  std::vector<Stated> states;         ///< x_k, K + 1 nodes
  std::vector<Rotors> rotor_thrusts;  ///< u_k [N], held over [t_k, t_k+1], K entries
  std::vector<int> waypoint_nodes;    ///< node index at which each waypoint is passed
  SolveStage point_mass, full_model;
  double point_mass_time_s = 0.0;     ///< the relaxation's optimum (an initial guess, not a bound)
};

/// Empty when the problem is well posed, else a message naming the field.
std::string validateProblem(const TimeOptimalProblem& problem, const SolverOptions& options);

/// Solves; never throws for a well-posed problem (a failed solve has converged = false and a
/// message). Throws std::invalid_argument with validateProblem's message otherwise.
TimeOptimalSolution solveTimeOptimal(const TimeOptimalProblem& problem, const SolverOptions& options = {});

/// The derived model the solver shoots with (the problem's drone parameters).
core::DroneModel solverModel(const TimeOptimalProblem& problem);

}  // namespace mppi::trajopt
