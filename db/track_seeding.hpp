#pragma once
// Primitives made for one course: the time-optimal flight through each consecutive waypoint
// triplet of a track, solved as Alg. 3 solves a random one (start at rest at the waypoint before
// the triplet, or at the track's start for the first; free end) and stored beside the rest.
// Alg. 6 answers a triplet with the nearest stored primitive; for a course flown again (laps,
// an inspection route) the exact one flies faster laps than the nearest of the random ones
// (docs/primitive-reference.md, "Primitives for the course"). A small tolerance keeps the
// primitive's state at w2 in the bin Alg. 6 looks in first.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/track.hpp"
#include "db/course_flight.hpp"
#include "db/trajopt/time_optimal_solver.hpp"

namespace mppi::db {

struct SeedParams {
  std::string model = "thesis-sim";  ///< a drone model of the database
  double tolerance_m = 0.05;         ///< waypoint tolerance of the solver
  float time_step_s = 0.01f;         ///< the database's resampling step
  /// The solver keeps this far from the track's obstacles: more than the controller's own 0.2 m,
  /// so that the rollouts spread about the primitive without touching them (obstacle scenarios,
  /// 20 runs: slalom 4.10 / 3.70 / 3.85 s at 0.2 / 0.5 / 0.8 m, docs/primitive-reference.md).
  double obstacle_clearance_m = 0.5;
  trajopt::SolverOptions solver;
  /// The whole track's budget (0: none): wall seconds from the start, and an absolute deadline
  /// (seconds since the Unix epoch; a caller's). No triplet starts past either; the ones left are
  /// "not solved", and a stage's CPU limit shrinks to what is left. Around obstacles a triplet
  /// runs up to four stages of solver.max_cpu_seconds each, so without this one mission of bad
  /// triplets held the server's solver for 316 s after its caller had given up at 5 s.
  double max_wall_s = 0.0;
  double deadline_unix_s = 0.0;
  /// The whole course's time-optimal flight is solved too, through every waypoint within this
  /// tolerance, after the triplets (0: not). Its outcome comes last, as triplet kCourseOutcome.
  double course_tolerance_m = 0.0;
};

/// SeedOutcome::triplet of the whole course's flight (SeedParams::course_tolerance_m).
constexpr int kCourseOutcome = -1;

/// One triplet's outcome (or the whole course's).
struct SeedOutcome {
  int triplet = 0;  ///< waypoints triplet .. triplet + 2 of the track, or kCourseOutcome
  bool stored = false;
  /// Seeded before (same model, track name, triplet and --nodes), or solved into a flight the
  /// file already holds (the same course under another name).
  bool already_there = false;
  std::int64_t primitive_id = 0;
  double flight_time_s = 0.0;
  std::string reason;  ///< why it was not stored
};

/// The provenance that marks a seeded primitive (its `solver` column): the solver settings, the
/// track's name, the triplet and a hash of the triplet's start and waypoints, so that a rerun
/// skips exactly the triplets solved before with the same settings - a course edited under the
/// same name gets its changed triplets solved again. A track file without a "name" is named by
/// its path as given, so the same file by another path is seeded again. `obstacles`
/// (obstacleKey) enter the hash.
std::string seedProvenance(const trajopt::SolverOptions& solver, const std::string& track_name, int triplet,
                           core::Vec3 start, const core::Vec3* waypoints, const std::string& obstacles = "");

/// Solves `track`'s whole course (from its start at rest through every waypoint, free end) within
/// `params.course_tolerance_m` and stores it in the course_flight table, replacing the one solved
/// before at that tolerance; `primitive_id` is then the flight's id. A failed solve is reported.
SeedOutcome seedCourseFlight(const std::string& path, const core::Track& track, const SeedParams& params,
                             std::ostream& progress);

/// Solves and stores every triplet of `track` into the database at `path`, one line of progress
/// per triplet on `progress`, around the track's obstacles (trajopt's keep-out constraints,
/// `params.obstacle_clearance_m` from them). A failed solve is reported, not thrown; the rest go on.
/// With `params.course_tolerance_m` > 0 the course flight follows (seedCourseFlight), its outcome last.
std::vector<SeedOutcome> seedTrackPrimitives(const std::string& path, const core::Track& track,
                                             const SeedParams& params, std::ostream& progress);

}  // namespace mppi::db
