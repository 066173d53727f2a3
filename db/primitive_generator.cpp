#include "db/primitive_generator.hpp"

#include <SQLiteCpp/Statement.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/drone_model.hpp"

namespace mppi::db {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string duration(double s) {
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(s) % 60);
  return buf;
}

/// One worker process: its share of the pending seeds, each committed as soon as it is solved.
[[noreturn]] void runWorker(const std::string& path, const GeneratorParams& params, const core::DroneParameters& drone,
                            const std::vector<std::uint64_t>& pending, int worker) {
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // die with the parent, never run on orphaned
  try {
    PrimitiveStore store(path, OpenMode::kReadWrite);
    for (size_t i = worker; i < pending.size(); i += params.jobs)
      recordAttempt(store, params.model, solveSeed(drone, pending[i], params), params.time_step_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nmppi-db generate: worker %d: %s\n", worker, e.what());
    std::_Exit(1);
  }
  std::_Exit(0);
}

}  // namespace

ModelRecord requireModel(PrimitiveStore& store, const std::string& model) {
  const std::optional<ModelRecord> found = store.model(model);
  if (found) return *found;
  // Name what the file holds, and how to add a model: init adds presets only.
  std::string in_file;
  for (const ModelRecord& r : store.models()) in_file += (in_file.empty() ? "" : ", ") + r.drone.name;
  std::string message = "unknown drone model '" + model + "'; this file holds " +
                        (in_file.empty() ? std::string("no model") : in_file) + ". ";
  if (core::findDronePreset(model))
    message += "Add it first: mppi-db init --model " + model;
  else
    message += "mppi-db init adds the presets (" + core::dronePresetNames() + ")";
  throw std::invalid_argument(message);
}

std::string solverName(const trajopt::SolverOptions& options) {
  return "ipopt-3.11 multiple-shooting " + std::to_string(options.nodes_per_segment) + " nodes/segment";
}

RawPrimitive primitiveFromSolution(const std::string& model, const trajopt::TimeOptimalProblem& problem,
                                   const trajopt::TimeOptimalSolution& solution, const Provenance& provenance) {
  if (problem.waypoints.size() != 3 || solution.waypoint_nodes.size() != 3)
    throw std::invalid_argument("a primitive comes from a flight through exactly 3 waypoints");
  // Alg. 3 line 4: the state closest to w1, looked for before w2 is reached.
  size_t closest = 0;
  double best = 1e300;
  for (size_t k = 0; k <= static_cast<size_t>(solution.waypoint_nodes[1]); ++k) {
    const double d = core::squaredNorm(solution.states[k].position - problem.waypoints[0]);
    if (d < best) best = d, closest = k;
  }
  RawPrimitive raw;
  Primitive& p = raw.primitive;
  p.model = model;
  for (int w = 0; w < 3; ++w) p.waypoints[w] = core::castVec<float>(problem.waypoints[w]);
  for (size_t k = closest; k < solution.states.size(); ++k) {
    p.states.push_back(core::castState<float>(solution.states[k]));
    // u_k is held over [t_k, t_k+1]; the last state keeps the last input.
    const trajopt::Rotors& u = solution.rotor_thrusts[std::min(k, solution.rotor_thrusts.size() - 1)];
    p.rotor_thrusts.push_back({float(u[0]), float(u[1]), float(u[2]), float(u[3])});
    raw.times.push_back(solution.times[k] - solution.times[closest]);
  }
  p.provenance = provenance;
  return raw;
}

trajopt::TimeOptimalProblem problemThrough(const core::DroneParameters& drone, core::Vec3 start,
                                           const std::vector<core::Vec3>& waypoints, double tolerance_m) {
  trajopt::TimeOptimalProblem problem;
  problem.drone = drone;
  problem.start.position = core::castVec<double>(start);
  for (const core::Vec3& w : waypoints) problem.waypoints.push_back(core::castVec<double>(w));
  problem.tolerance_m = tolerance_m;
  return problem;
}

trajopt::TimeOptimalProblem trackProblem(const core::DroneParameters& drone, std::uint64_t seed,
                                         const GeneratorParams& params) {
  core::TrackGeneratorParams tp = params.track;
  tp.waypoints = 3;
  // Alg. 3's tracks exactly as the shipped database was generated (the same seed gives the same
  // primitive): primitives are translation invariant, so their height above the ground is moot.
  tp.min_height_m = 0.0f;
  const core::Track track = core::generateTrack(tp, seed);
  return problemThrough(drone, track.start, track.waypoints, params.tolerance_m);
}

Attempt solvePrimitive(const std::string& model, const trajopt::TimeOptimalProblem& problem,
                       const trajopt::SolverOptions& solver, Provenance provenance) {
  Attempt a;
  const auto t0 = Clock::now();
  try {
    const trajopt::TimeOptimalSolution solution = trajopt::solveTimeOptimal(problem, solver);
    a.iterations = solution.point_mass.iterations + solution.full_model.iterations;
    a.flight_time_s = solution.total_time_s;
    const trajopt::SolutionReport report = trajopt::checkSolution(problem, solution);
    a.solve_time_s = secondsSince(t0);
    if (!report.passed) {
      a.reason = report.summary();
      return a;
    }
    provenance.compute_time_s = a.solve_time_s;
    a.primitive = primitiveFromSolution(model, problem, solution, provenance);
    a.stored = true;
  } catch (const std::exception& e) {
    a.reason = e.what();
    a.solve_time_s = secondsSince(t0);
  }
  return a;
}

Attempt solveSeed(const core::DroneParameters& drone, std::uint64_t seed, const GeneratorParams& params) {
  std::string solver = solverName(params.solver);
  if (params.limit_margin < 1.0) {  // the provenance says which limits the flight kept to
    char margin[48];
    std::snprintf(margin, sizeof margin, ", limits x%.2f", params.limit_margin);
    solver += margin;
  }
  Attempt a = solvePrimitive(params.model, trackProblem(drone, seed, params), params.solver,
                             {solver, params.tolerance_m, static_cast<std::int64_t>(seed), 0.0});
  a.seed = seed;
  return a;
}

core::DroneParameters withLimitMargin(core::DroneParameters drone, double margin) {
  const auto f = static_cast<float>(margin);
  drone.rotor_thrust_max_n = drone.rotor_thrust_min_n + f * (drone.rotor_thrust_max_n - drone.rotor_thrust_min_n);
  drone.body_rate_xy_max_rad_s *= f;
  drone.body_rate_z_max_rad_s *= f;
  return drone;
}

std::set<std::uint64_t> finishedSeeds(PrimitiveStore& store, const std::string& model) {
  const std::int64_t id = requireModel(store, model).id;
  SQLite::Statement q(store.database(),
                      "SELECT seed FROM generation_log WHERE model_id = ?1 "
                      "UNION SELECT seed FROM primitive WHERE model_id = ?1 AND solver LIKE 'ipopt%'");
  q.bind(1, id);
  std::set<std::uint64_t> seeds;
  while (q.executeStep()) seeds.insert(static_cast<std::uint64_t>(q.getColumn(0).getInt64()));
  return seeds;
}

void recordAttempt(PrimitiveStore& store, const std::string& model, const Attempt& attempt, float time_step_s) {
  std::int64_t primitive_id = 0;
  std::string reason = attempt.reason;
  bool stored = attempt.stored && attempt.primitive.has_value();
  if (stored) {
    try {
      primitive_id = store.importPrimitive(*attempt.primitive, time_step_s);
    } catch (const std::invalid_argument& e) {
      stored = false;
      reason = std::string("import refused it: ") + e.what();
    }
  }
  SQLite::Statement q(store.database(),
                      "INSERT OR REPLACE INTO generation_log (model_id, seed, status, reason, primitive_id, "
                      "flight_time_s, solve_time_s, iterations) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  q.bind(1, requireModel(store, model).id);
  q.bind(2, static_cast<std::int64_t>(attempt.seed));
  q.bind(3, stored ? "stored" : "failed");
  q.bind(4, reason);
  if (stored)
    q.bind(5, primitive_id);
  else
    q.bind(5);
  q.bind(6, attempt.flight_time_s);
  q.bind(7, attempt.solve_time_s);
  q.bind(8, attempt.iterations);
  q.exec();
  if (!stored) std::fprintf(stderr, "\nmppi-db generate: seed %llu failed: %s\n", static_cast<unsigned long long>(attempt.seed), reason.c_str());
}

GenerateSummary generatePrimitives(const std::string& path, const GeneratorParams& params, std::ostream& progress) {
  if (params.count < 1) throw std::invalid_argument("--count must be at least 1");
  if (params.jobs < 1 || params.jobs > 256) throw std::invalid_argument("--jobs must be in [1, 256]");
  if (params.shards < 1 || params.shard < 0 || params.shard >= params.shards)
    throw std::invalid_argument("--shard must be i/n with 0 <= i < n (got " + std::to_string(params.shard) + "/" +
                                std::to_string(params.shards) + ")");
  if (!(params.limit_margin > 0.0 && params.limit_margin <= 1.0))
    throw std::invalid_argument("--limit-margin must be in (0, 1] (got " + std::to_string(params.limit_margin) + ")");
  const auto t0 = Clock::now();
  GenerateSummary summary;
  std::vector<std::uint64_t> pending;
  core::DroneParameters drone;
  const std::uint64_t last = params.first_seed + static_cast<std::uint64_t>(params.count) - 1;
  {
    PrimitiveStore store(path, OpenMode::kReadWrite);
    drone = withLimitMargin(requireModel(store, params.model).drone, params.limit_margin);
    if (const std::string e = core::validateDroneParameters(drone); !e.empty())
      throw std::invalid_argument("--limit-margin " + std::to_string(params.limit_margin) +
                                  " leaves no flyable drone: " + e);
    // Every seed's problem is the same but for its waypoints: fail here, not in every worker.
    if (const std::string e = trajopt::validateProblem(trackProblem(drone, params.first_seed, params), params.solver);
        !e.empty())
      throw std::invalid_argument(e);
    const std::set<std::uint64_t> done = finishedSeeds(store, params.model);
    for (std::uint64_t s = params.first_seed; s <= last; ++s) {
      if ((s - params.first_seed) % static_cast<std::uint64_t>(params.shards) != static_cast<std::uint64_t>(params.shard))
        continue;
      if (done.count(s))
        ++summary.skipped;
      else
        pending.push_back(s);
    }
  }
  progress << "mppi-db generate: " << params.model << ", seeds " << params.first_seed << ".." << last;
  if (params.shards > 1) progress << " (shard " << params.shard << "/" << params.shards << ")";
  progress << ": "
           << summary.skipped << " already done, " << pending.size() << " to solve with " << params.jobs << " worker"
           << (params.jobs > 1 ? "s" : "") << "\n" << std::flush;
  if (pending.empty()) return summary;

  std::fflush(nullptr);
  std::vector<pid_t> workers;
  for (int w = 0; w < params.jobs && w < static_cast<int>(pending.size()); ++w) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) runWorker(path, params, drone, pending, w);
    workers.push_back(pid);
  }

  // The parent only watches: progress from the log rows of this run.
  PrimitiveStore monitor(path, OpenMode::kReadOnly);
  const std::int64_t id = requireModel(monitor, params.model).id;
  auto counts = [&] {
    SQLite::Statement q(monitor.database(),
                        "SELECT coalesce(sum(status = 'stored'), 0), coalesce(sum(status = 'failed'), 0) FROM generation_log "
                        "WHERE model_id = ?1 AND seed BETWEEN ?2 AND ?3 AND (seed - ?2) % ?4 = ?5");
    q.bind(1, id);
    q.bind(2, static_cast<std::int64_t>(params.first_seed));
    q.bind(3, static_cast<std::int64_t>(last));
    q.bind(4, params.shards);  // other shards may write the same file
    q.bind(5, params.shard);
    q.executeStep();
    return std::pair<int, int>(q.getColumn(0).getInt(), q.getColumn(1).getInt());
  };
  const auto [stored0, failed0] = counts();
  const bool tty = isatty(STDERR_FILENO) && &progress == &std::cerr;
  double last_line = -1e9;
  size_t running = workers.size();
  for (;;) {
    for (pid_t& pid : workers) {
      if (pid <= 0) continue;
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) ++summary.crashed_workers;
        pid = 0;
        --running;
      }
    }
    const auto [stored, failed] = counts();
    summary.stored = stored - stored0;
    summary.failed = failed - failed0;
    const int done = summary.stored + summary.failed;
    const double elapsed = secondsSince(t0);
    const double rate = done / std::max(elapsed, 1e-9);
    const double total = static_cast<double>(pending.size());
    const double eta = rate > 0 ? (total - done) / rate : 0.0;
    if (tty || elapsed - last_line >= 10.0 || running == 0) {
      const int width = 30, filled = static_cast<int>(width * done / static_cast<double>(pending.size()));
      char line[200];
      std::snprintf(line, sizeof line, "[%s%s] %d/%zu %3.0f%% %.2f/s ETA %s stored %d failed %d", std::string(filled, '#').c_str(),
                    std::string(width - filled, '.').c_str(), done, pending.size(), 100.0 * done / total, rate,
                    duration(eta).c_str(), summary.stored, summary.failed);
      progress << (tty ? "\r" : "") << line << (tty ? "" : "\n") << std::flush;
      last_line = elapsed;
    }
    if (running == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  if (tty) progress << "\n";
  summary.wall_s = secondsSince(t0);
  return summary;
}

}  // namespace mppi::db
