#pragma once
// The checks every time-optimal solution passes before it is stored (issue 5): its inputs
// re-simulated with the core RK4 reproduce its states, rotor thrusts and body rates stay within
// limits, every waypoint is within tolerance, every node but the start and the end keeps out of
// the obstacles, and the time is not below the point-mass bound.
#include <string>
#include <vector>

#include "db/trajopt/time_optimal_solver.hpp"

namespace mppi::trajopt {

struct CheckThresholds {
  double max_interval_defect = 1e-5;  ///< one RK4 step from x_k vs x_k+1, max abs component
  double limit_slack = 1e-5;       ///< allowed excess over rotor, rate and waypoint limits
};

struct SolutionReport {
  bool passed = false;
  std::vector<std::string> failures;  ///< one line each, empty when passed
  double max_interval_defect = 0.0;   ///< each interval re-simulated from its solved start (checked)
  double max_state_defect = 0.0;      ///< the inputs re-simulated open loop from the start, in double
                                      ///< (reported: the open-loop drone amplifies 1e-9 defects over seconds)
  double max_state_defect_float = 0.0;  ///< the same in float, the rollouts' precision (reported)
  double max_rotor_excess_n = 0.0;      ///< beyond [T_min, T_max]; 0 when within
  double max_rate_excess_rad_s = 0.0;   ///< beyond the body-rate limits at the nodes
  double max_waypoint_excess_m = 0.0;   ///< distance beyond the tolerance
  double max_keep_out_depth = 0.0;      ///< 1 - g (keep_out.hpp) at the deepest node inside a region; 0 when none
  double lower_bound_s = 0.0;           ///< point-mass bound (0 when not applicable)
  bool bound_applies = false;           ///< the bound assumes a start at rest
  std::string summary() const;          ///< "passed" or the failures joined
};

SolutionReport checkSolution(const TimeOptimalProblem& problem, const TimeOptimalSolution& solution,
                             const CheckThresholds& thresholds = {});

}  // namespace mppi::trajopt
