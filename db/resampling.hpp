#pragma once
// Section 4.2.2: every primitive is stored at one fixed time step. Positions, velocities and
// rates interpolate linearly; attitudes with slerp (the thesis interpolated quaternions
// linearly, which leaves non-unit quaternions between samples); inputs are held (the solver's
// inputs are piecewise constant over a node).
#include <vector>

#include "core/drone_model.hpp"
#include "db/primitive.hpp"

namespace mppi::db {

/// Resamples samples taken at `times` (strictly increasing) to `step`. Throws std::invalid_argument.
void resample(const std::vector<double>& times, Primitive* p, float step);

/// Alg. 3 line 5: translate so that the first state is at the origin (waypoints too).
void moveToOrigin(Primitive* p);

/// Completes the input forms: collective thrust and desired rates from rotor thrusts, or rotor
/// thrusts from (F_t, omega_d) through Eq. 2.14-2.17, for the given model.
void completeInputs(const core::DroneModel& model, Primitive* p);

}  // namespace mppi::db
