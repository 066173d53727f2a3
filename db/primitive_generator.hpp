#pragma once
// Alg. 3 as a command: random tracks (start, 3 waypoints; Fig. 4.2), a time-optimal flight
// through each (trajopt), checked, cut at the state closest to w1 and stored through the
// primitive store's import (which moves it to the origin, resamples and bins it). Every seed
// tried leaves a generation_log row, so a rerun skips finished seeds and failures keep their
// reason. Workers are processes (IPOPT with MUMPS is not thread-safe); each commits its own
// results, so a crash loses at most the primitives being solved.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "db/primitive_store.hpp"
#include "db/trajopt/solution_checks.hpp"
#include "db/trajopt/time_optimal_solver.hpp"
#include "core/track.hpp"

namespace mppi::db {

struct GeneratorParams {
  std::string model = "thesis-sim";  ///< a drone model of the database
  std::uint64_t first_seed = 1;
  int count = 1000;                  ///< seeds first_seed .. first_seed + count - 1
  int jobs = 1;                      ///< worker processes
  /// This run's share of the seeds (a task of a job array, deploy/slurm): those whose offset from
  /// first_seed is shard modulo shards, so every shard gets easy and hard seeds alike.
  int shard = 0, shards = 1;
  double tolerance_m = 0.3;          ///< waypoint tolerance of the solver
  /// Fraction of the model's rotor thrust range and body-rate limits the solver may use (1: all
  /// of it, Alg. 3). Below 1 the flights keep a margin the tracking controller can catch up
  /// with (a drone that lags a flight at its limits never closes the gap: docs/realistic-plant.md).
  double limit_margin = 1.0;
  float time_step_s = 0.01f;         ///< the database's resampling step
  core::TrackGeneratorParams track;   ///< waypoints forced to 3
  trajopt::SolverOptions solver;
};

/// `drone` with the share `margin` of its rotor thrust range (above T_min) and body-rate limits.
core::DroneParameters withLimitMargin(core::DroneParameters drone, double margin);

/// One seed's outcome.
struct Attempt {
  std::uint64_t seed = 0;
  bool stored = false;
  std::string reason;          ///< why it failed
  double flight_time_s = 0.0;  ///< the whole track's optimal time
  double solve_time_s = 0.0;
  int iterations = 0;          ///< IPOPT iterations, both stages
  std::optional<RawPrimitive> primitive;
};

/// The time-optimal flight of `drone` from rest at `start` through `waypoints` within
/// `tolerance_m` of each, free end (Alg. 3's problem, for a generated track or a user's).
trajopt::TimeOptimalProblem problemThrough(const core::DroneParameters& drone, core::Vec3 start,
                                           const std::vector<core::Vec3>& waypoints, double tolerance_m);

/// The time-optimal problem of `seed`: Fig. 4.2's track (start at rest, 3 waypoints, free end).
trajopt::TimeOptimalProblem trackProblem(const core::DroneParameters& drone, std::uint64_t seed,
                                         const GeneratorParams& params);

/// Solves and checks `problem` (3 waypoints) and, when it passes, makes the primitive with
/// `provenance` (its compute time filled in); never throws for a solver failure.
Attempt solvePrimitive(const std::string& model, const trajopt::TimeOptimalProblem& problem,
                       const trajopt::SolverOptions& solver, Provenance provenance);

/// Builds the track of `seed`, solves and checks it; never throws for a solver failure.
Attempt solveSeed(const core::DroneParameters& drone, std::uint64_t seed, const GeneratorParams& params);

/// The model's record, or std::invalid_argument naming it and how to add it.
ModelRecord requireModel(PrimitiveStore& store, const std::string& model);

/// Alg. 3 lines 4-5: the part of the flight from the state closest to w1 on (the import moves it
/// to the origin), with its waypoints and provenance.
RawPrimitive primitiveFromSolution(const std::string& model, const trajopt::TimeOptimalProblem& problem,
                                   const trajopt::TimeOptimalSolution& solution, const Provenance& provenance);

/// Seeds of `model` that need no work: logged, or stored by the solver without a log row.
std::set<std::uint64_t> finishedSeeds(PrimitiveStore& store, const std::string& model);

/// Stores the primitive (when there is one) and the log row.
void recordAttempt(PrimitiveStore& store, const std::string& model, const Attempt& attempt, float time_step_s);

struct GenerateSummary {
  int skipped = 0, stored = 0, failed = 0;
  int crashed_workers = 0;
  double wall_s = 0.0;
};

/// Runs Alg. 3 over the seed range into the database at `path` with `params.jobs` worker
/// processes; draws a progress bar with rate and ETA on `progress`.
GenerateSummary generatePrimitives(const std::string& path, const GeneratorParams& params, std::ostream& progress);

/// The solver's name in the provenance.
std::string solverName(const trajopt::SolverOptions& options);

}  // namespace mppi::db
