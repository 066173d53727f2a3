#include "db/track_seeding.hpp"

#include <SQLiteCpp/Statement.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>
#include <stdexcept>

#include "db/primitive_generator.hpp"
#include "db/primitive_store.hpp"
#include "db/resampling.hpp"
#include "db/trajopt/solution_checks.hpp"

namespace mppi::db {

namespace {

/// The flight of a solved course, resampled to `time_step_s` as the primitives are (positions
/// and velocities linear, attitudes by slerp). Throws std::invalid_argument for a sample a
/// controller must not track.
CourseFlight courseFlightFromSolution(const std::string& model, const std::string& course, double tolerance_m,
                                      const trajopt::TimeOptimalSolution& solution, float time_step_s,
                                      const std::string& solver) {
  if (solution.states.size() < 2 || solution.times.size() != solution.states.size())
    throw std::invalid_argument("course flight: the solution has no flight");
  Primitive p;  // resampled as a primitive is, then moved out
  for (const trajopt::Stated& s : solution.states) p.states.push_back(core::castState<float>(s));
  resample(solution.times, &p, time_step_s);
  const std::string implausible = implausibleSamples(p);
  if (!implausible.empty()) throw std::invalid_argument("course flight: " + implausible);
  CourseFlight f;
  f.model = model;
  f.course = course;
  f.tolerance_m = tolerance_m;
  f.time_step_s = time_step_s;
  f.states = std::move(p.states);
  for (const int node : solution.waypoint_nodes)
    f.waypoint_times_s.push_back(static_cast<float>(solution.times.at(static_cast<size_t>(node)) - solution.times[0]));
  f.solver = solver;
  return f;
}

/// seedCourseFlight into a store already open, for its model.
SeedOutcome seedCourseFlightInto(PrimitiveStore& store, const ModelRecord& model, const core::Track& track,
                                 const SeedParams& params, std::ostream& progress) {
  if (track.waypoints.empty()) throw std::invalid_argument("track '" + track.name + "' has no waypoints");
  if (!(params.course_tolerance_m > 0.0)) throw std::invalid_argument("course flight: tolerance must be > 0");
  SeedOutcome o;
  o.triplet = kCourseOutcome;
  char tol[48];
  std::snprintf(tol, sizeof tol, ", course tolerance %.3g m", params.course_tolerance_m);
  const std::string provenance = solverName(params.solver) + tol + ", track " + track.name;
  const std::string course = courseKey(track.waypoints, track.obstacles);
  // Solved before from the same start with the same solver settings: that flight (a rerun of a
  // mission is answered from the file, as its triplets are).
  if (const auto stored = findCourseFlight(store.database(), params.model, course, params.course_tolerance_m);
      stored && stored->solver == provenance && core::norm(stored->states.front().position - track.start) < 1e-4f) {
    o.already_there = true;
    o.primitive_id = stored->id;
    o.flight_time_s = stored->duration();
    progress << "seed " << track.name << " whole course: already there (course flight " << o.primitive_id << ")\n"
             << std::flush;
    return o;
  }
  trajopt::TimeOptimalProblem problem =
      problemThrough(model.drone, track.start, track.waypoints, params.course_tolerance_m);
  problem.obstacles = track.obstacles;
  problem.obstacle_clearance_m = params.obstacle_clearance_m;
  // The whole course is one problem as large as all its triplets together: within a budget it
  // gets what is left of it (two stages), not the per-triplet cap.
  trajopt::SolverOptions solver = params.solver;
  if (params.max_wall_s > 0.0) solver.max_cpu_seconds = std::max(1.0, 0.5 * params.max_wall_s);
  const auto started = std::chrono::steady_clock::now();
  try {
    const trajopt::TimeOptimalSolution solution = trajopt::solveTimeOptimal(problem, solver);
    o.flight_time_s = solution.total_time_s;
    const trajopt::SolutionReport report = trajopt::checkSolution(problem, solution);
    if (!report.passed) {
      o.reason = report.summary();
    } else {
      CourseFlight flight = courseFlightFromSolution(params.model, course, params.course_tolerance_m, solution,
                                                     params.time_step_s, provenance);
      o.primitive_id = storeCourseFlight(store.database(), model.id, flight);
      o.stored = true;
    }
  } catch (const std::exception& e) {
    o.reason = e.what();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  progress << "seed " << track.name << " whole course: ";
  if (o.stored)
    progress << "course flight " << o.primitive_id << " (" << o.flight_time_s << " s flight, solved in " << wall
             << " s)\n";
  else
    progress << "failed: " << o.reason << "\n";
  progress << std::flush;
  return o;
}

}  // namespace

std::string seedProvenance(const trajopt::SolverOptions& solver, const std::string& track_name, int triplet,
                           core::Vec3 start, const core::Vec3* waypoints, const std::string& obstacles) {
  char course[24];
  std::snprintf(course, sizeof course, " (course %08llx)",
                static_cast<unsigned long long>(courseHash(start, waypoints, 3, obstacles) & 0xffffffffull));
  return solverName(solver) + ", seeded: track " + track_name + " triplet " + std::to_string(triplet) + course;
}

std::vector<SeedOutcome> seedTrackPrimitives(const std::string& path, const core::Track& track,
                                             const SeedParams& params, std::ostream& progress) {
  if (track.waypoints.size() < 3)
    throw std::invalid_argument("track '" + track.name + "' has " + std::to_string(track.waypoints.size()) +
                                " waypoints; a primitive passes 3");
  if (track.name.empty()) throw std::invalid_argument("the track needs a name (it marks the seeded primitives)");
  PrimitiveStore store(path, OpenMode::kReadWrite);
  const ModelRecord model = requireModel(store, params.model);
  const int triplets = static_cast<int>(track.waypoints.size()) - 2;
  std::vector<SeedOutcome> outcomes;
  const auto started = std::chrono::steady_clock::now();
  // Seconds left of the budget (SeedParams), or infinity without one.
  const auto left = [&] {
    double s = std::numeric_limits<double>::infinity();
    if (params.max_wall_s > 0.0)
      s = params.max_wall_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (params.deadline_unix_s > 0.0)
      s = std::min(s, params.deadline_unix_s -
                          std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
    return s;
  };
  for (int k = 0; k < triplets; ++k) {
    SeedOutcome o;
    o.triplet = k;
    const core::Vec3 start = k == 0 ? track.start : track.waypoints[k - 1];
    const std::string provenance = seedProvenance(params.solver, track.name, k, start, &track.waypoints[k],
                                                  obstacleKey(track.obstacles, params.obstacle_clearance_m));
    SQLite::Statement seen(store.database(),
                           "SELECT id FROM primitive WHERE model_id = ?1 AND solver = ?2 ORDER BY id LIMIT 1");
    seen.bind(1, model.id);
    seen.bind(2, provenance);
    if (seen.executeStep()) {
      o.already_there = true;
      o.primitive_id = seen.getColumn(0).getInt64();
      progress << "seed " << track.name << " triplet " << k + 1 << "/" << triplets << ": already there (primitive "
               << o.primitive_id << ")\n"
               << std::flush;
      outcomes.push_back(o);
      continue;
    }
    const double budget_s = left();
    if (budget_s <= 0.0) {
      o.reason = "not solved: the mission's time budget was spent";
      progress << "seed " << track.name << " triplet " << k + 1 << "/" << triplets << ": " << o.reason << "\n"
               << std::flush;
      outcomes.push_back(o);
      continue;
    }
    const std::vector<core::Vec3> triplet(track.waypoints.begin() + k, track.waypoints.begin() + k + 3);
    trajopt::TimeOptimalProblem problem = problemThrough(model.drone, start, triplet, params.tolerance_m);
    problem.obstacles = track.obstacles;
    problem.obstacle_clearance_m = params.obstacle_clearance_m;
    trajopt::SolverOptions solver = params.solver;
    solver.max_cpu_seconds = std::min(solver.max_cpu_seconds, std::max(1.0, budget_s));
    // The provenance names params.solver's options, so that a rerun finds the stored primitive.
    Attempt a = solvePrimitive(params.model, problem, solver, {provenance, params.tolerance_m, 0, 0.0});
    o.flight_time_s = a.flight_time_s;
    o.reason = a.reason;
    if (a.stored) {
      try {
        // The same flight stored before under another mission name is that row (the import's
        // criterion): already there, not stored anew (it was reported STORED with the old id).
        std::vector<RawPrimitive> one;
        one.push_back(std::move(*a.primitive));
        size_t existing = 0;
        o.primitive_id = store.importAll(std::move(one), params.time_step_s, {}, &existing).front();
        o.stored = existing == 0;
        o.already_there = existing > 0;
      } catch (const std::exception& e) {
        o.reason = e.what();
      }
    }
    progress << "seed " << track.name << " triplet " << k + 1 << "/" << triplets << ": ";
    if (o.already_there)
      progress << "solved again, already there (primitive " << o.primitive_id << ")\n";
    else if (o.stored)
      progress << "primitive " << o.primitive_id << " (" << o.flight_time_s << " s flight)\n";
    else
      progress << "failed: " << o.reason << "\n";
    progress << std::flush;
    outcomes.push_back(o);
  }
  if (params.course_tolerance_m > 0.0) {
    const double budget_s = left();
    if (budget_s <= 0.0) {
      SeedOutcome o;
      o.triplet = kCourseOutcome;
      o.reason = "not solved: the mission's time budget was spent";
      progress << "seed " << track.name << " whole course: " << o.reason << "\n" << std::flush;
      outcomes.push_back(o);
    } else {
      SeedParams course = params;  // what is left of the budget, the deadline included
      course.max_wall_s = std::isfinite(budget_s) ? budget_s : 0.0;
      course.deadline_unix_s = 0.0;
      outcomes.push_back(seedCourseFlightInto(store, model, track, course, progress));
    }
  }
  return outcomes;
}

SeedOutcome seedCourseFlight(const std::string& path, const core::Track& track, const SeedParams& params,
                             std::ostream& progress) {
  PrimitiveStore store(path, OpenMode::kReadWrite);
  return seedCourseFlightInto(store, requireModel(store, params.model), track, params, progress);
}

}  // namespace mppi::db
