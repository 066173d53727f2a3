#pragma once
// The reference problem of issue 5: rpg_time_optimal's split-S track (tracks/track.yaml) for its
// quad (quads/quad.yaml, the thesis's Table 5.1 drone) as CPC and TOGT fly it: start at rest at
// (-5, 4.5, 1.2), 19 gates cycling through the 7 of the track, end at (4.75, -0.9, 1.2) at rest,
// tolerance 0.3 m, g = 9.801, omega_z limit 3 rad/s. Published optimum: 17.60 s (TOGT).
#include "db/trajopt/time_optimal_solver.hpp"

namespace mppi::trajopt {

TimeOptimalProblem splitSProblem();

}  // namespace mppi::trajopt
