#pragma once
// A motion primitive: a short time-optimal flight through three waypoints (thesis 4.1), stored
// moved to the origin (Alg. 3 line 5) and resampled to a fixed time step (4.2.2).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/state.hpp"

namespace mppi::db {

using RotorThrusts = std::array<float, core::kRotorCount>;

struct Provenance {
  std::string solver;          ///< e.g. "ipopt-3.11", "synthetic"
  double tolerance_m = 0.0;    ///< waypoint tolerance the solver used
  std::int64_t seed = 0;       ///< track seed
  double compute_time_s = 0.0;
};

struct Primitive {
  std::int64_t id = 0;                  ///< 0 until stored
  std::string model;                    ///< drone model name
  std::array<core::Vec3, 3> waypoints;  ///< w1, w2, w3 of the track, in the primitive's frame
  float time_step_s = 0.0f;
  std::vector<core::State> states;      ///< states[0] at the origin after import
  std::vector<RotorThrusts> rotor_thrusts;  ///< T_i per state (the solver's input)
  std::vector<core::Control> controls;      ///< (F_t, omega_d) per state, what MPPI uses
  Provenance provenance;

  float duration() const { return states.empty() ? 0.0f : time_step_s * static_cast<float>(states.size() - 1); }
  float pathLength() const;
};

}  // namespace mppi::db
