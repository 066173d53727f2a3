// mppi-db: create, fill, inspect and check the primitive database.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "core/preset_settings.hpp"
#include "core/track.hpp"
#include "db/primitive_generator.hpp"
#include "db/primitive_index.hpp"
#include "db/primitive_json.hpp"
#include "db/primitive_merge.hpp"
#include "db/primitive_store.hpp"
#include "db/track_seeding.hpp"
#include "db/trajopt/solution_checks.hpp"

namespace {

using namespace mppi;

/// A one-line progress bar on stderr with rate and ETA, redrawn at most every 100 ms.
class Progress {
 public:
  explicit Progress(std::string what) : what_(std::move(what)), start_(std::chrono::steady_clock::now()) {}
  void operator()(size_t done, size_t total) {
    const auto now = std::chrono::steady_clock::now();
    if (done != total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0.0 ? static_cast<double>(done) / s : 0.0;
    const int width = 30, filled = total ? static_cast<int>(width * done / total) : width;
    std::fprintf(stderr, "\r%s [%s%s] %zu/%zu %.0f/s ETA %.0f s ", what_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total, rate,
                 rate > 0.0 ? static_cast<double>(total - done) / rate : 0.0);
    if (done == total) std::fprintf(stderr, "\n");
  }

 private:
  std::string what_;
  std::chrono::steady_clock::time_point start_, last_;
};

/// A waypoint of a flag (CLI11's expected(3) counts the values); refuses what the server's
/// QueryPrimitive refuses (non-finite values).
core::Vec3 parseVec(const std::vector<double>& v, const char* flag) {
  if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    throw std::invalid_argument(std::string(flag) + " takes three finite coordinates x y z");
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mppi-db: the motion-primitive database (SQLite) of the MPPI server"};
  app.require_subcommand(1);
  std::string path = "primitives.db";
  app.add_option("--db", path, "database file")->capture_default_str();

  auto* init = app.add_subcommand("init", "create the database (or migrate it) and add drone models");
  std::vector<std::string> init_models{"thesis-sim", "mrs-x500"};
  db::BinParams bins;
  init->add_option("--model", init_models, "drone presets to add")->capture_default_str();
  init->add_option("--alpha-xy", bins.alpha_xy_m, "radial bin resolution [m]")->capture_default_str();
  init->add_option("--alpha-z", bins.alpha_z_m, "vertical bin resolution [m]")->capture_default_str();
  init->add_option("--z-min", bins.z_min_m, "height where bin_z 0 starts [m]")->capture_default_str();

  auto* import = app.add_subcommand("import", "import primitives from JSON (see db/primitive_json.hpp for the format)");
  std::string input;
  float step = 0.01f;
  import->add_option("file", input, "JSON file")->required()->check(CLI::ExistingFile);
  import->add_option("--time-step", step, "resample to this time step [s]")->capture_default_str();

  auto* exporter = app.add_subcommand("export", "write primitives as JSON (the import format)");
  std::string output, model_name;
  exporter->add_option("file", output, "output JSON file")->required();
  exporter->add_option("--model", model_name, "only this drone model");

  auto* reindex = app.add_subcommand("reindex", "recompute the bins of a model (e.g. after changing its resolutions)");
  std::string reindex_model = "thesis-sim";
  reindex->add_option("--model", reindex_model, "drone model")->capture_default_str();

  auto* query = app.add_subcommand("query", "Alg. 6: the primitive for a waypoint triplet");
  std::vector<double> w1, w2, w3;
  std::string query_model = "thesis-sim";
  query->add_option("--w1", w1, "x y z")->required()->expected(3);
  query->add_option("--w2", w2, "x y z")->required()->expected(3);
  query->add_option("--w3", w3, "x y z")->required()->expected(3);
  query->add_option("--model", query_model, "drone model")->capture_default_str();

  auto* stats = app.add_subcommand("stats", "counts, bins filled and data range per model");
  auto* check = app.add_subcommand("check", "integrity: SQLite, foreign keys, bins of every state");
  auto* generate = app.add_subcommand(
      "generate",
      "Alg. 3: solve random tracks time-optimally and store them (parallel, resumable: a rerun skips finished seeds)");
  db::GeneratorParams gen;
  generate->add_option("--model", gen.model, "drone model of the database")->capture_default_str();
  generate->add_option("--count", gen.count, "number of seeds")->capture_default_str()->check(CLI::PositiveNumber);
  generate->add_option("--first-seed", gen.first_seed, "first track seed")->capture_default_str();
  generate->add_option("--jobs,-j", gen.jobs, "worker processes")->capture_default_str()->check(CLI::Range(1, 256));
  std::string shard = "0/1";
  generate
      ->add_option("--shard", shard,
                   "i/n: solve only the seeds whose offset from --first-seed is i modulo n (a job array's task i of "
                   "n, each into its own file; join them with `mppi-db merge`)")
      ->capture_default_str();
  generate->add_option("--tolerance", gen.tolerance_m, "waypoint tolerance [m]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  generate
      ->add_option("--limit-margin", gen.limit_margin,
                   "share of the model's rotor thrust range and body-rate limits the flights may use (1: all)")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 1.0));
  generate->add_option("--nodes", gen.solver.nodes_per_segment, "shooting intervals per segment")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000));
  generate->add_option("--r-min", gen.track.r_min_m, "waypoint distance min [m]")->capture_default_str();
  generate->add_option("--r-max", gen.track.r_max_m, "waypoint distance max [m]")->capture_default_str();
  generate->add_option("--time-step", gen.time_step_s, "resample to this time step [s]")->capture_default_str();
  // The time-optimal flight through a track of one's own (the baseline of a lap time).
  auto* solve =
      app.add_subcommand("solve", "the time-optimal flight (Eq. 4.1) through a track's waypoints; needs no database");
  std::string track_path, solve_model = "thesis-sim", solve_csv;
  double solve_tolerance = 0.5;
  bool end_at_rest = false;
  trajopt::SolverOptions solve_options;
  solve
      ->add_option("--track", track_path,
                   "track JSON {\"start\": [x,y,z], \"waypoints\": [[x,y,z], ...]} (mppi-sim --save-track)")
      ->required()
      ->check(CLI::ExistingFile);
  solve->add_option("--model", solve_model, "drone preset")->capture_default_str();
  solve->add_option("--tolerance", solve_tolerance, "waypoint tolerance [m] (the flights' d_w: 0.5)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  solve->add_option("--nodes", solve_options.nodes_per_segment, "shooting intervals per segment")
      ->capture_default_str()
      ->check(CLI::Range(2, 200));
  solve->add_option("--max-seconds", solve_options.max_cpu_seconds, "IPOPT's CPU time limit per stage")
      ->capture_default_str();
  std::string solve_end = "free", solve_json;
  bool solve_import = false;
  float solve_step = 0.01f;
  solve->add_option("--end", solve_end, "free: any state at the last waypoint (Alg. 3's flights); rest: stop there")
      ->capture_default_str()
      ->check(CLI::IsMember({"free", "rest"}));
  solve->add_flag("--end-at-rest", end_at_rest, "the same as --end rest");
  solve->add_option("--csv", solve_csv, "write the flight (t, state, rotor thrusts) per node to this CSV");
  solve->add_option(
      "--json", solve_json,
      "write the flight from the state closest to w1 on, in the import format (3-waypoint tracks: a primitive)");
  solve->add_flag("--import", solve_import,
                  "store that primitive in the --db file (its model must be there: mppi-db init)");
  solve->add_option("--time-step", solve_step, "with --import: resample to this time step [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  double solve_clearance = trajopt::TimeOptimalProblem{}.obstacle_clearance_m;
  solve->add_option("--obstacle-clearance", solve_clearance, "distance kept from the track's obstacles [m]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  auto* seed = app.add_subcommand(
      "seed",
      "primitives for one course: every waypoint triplet of a track solved time-optimally and stored "
      "(for a course flown again; a rerun skips the triplets already there)");
  db::SeedParams seed_params;
  std::string seed_track;
  seed->add_option("--track", seed_track, "track JSON (mppi-sim --save-track; data/tracks/)")
      ->required()
      ->check(CLI::ExistingFile);
  seed->add_option("--model", seed_params.model, "drone model of the database")->capture_default_str();
  seed->add_option("--tolerance", seed_params.tolerance_m,
                   "waypoint tolerance [m] (small: the primitive's state at w2 stays in the bin Alg. 6 reads)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  seed->add_option("--nodes", seed_params.solver.nodes_per_segment, "shooting intervals per segment")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000));
  double course_tolerance = -1.0;
  seed->add_option("--course-tolerance", course_tolerance,
                   "solve the whole course's time-optimal flight too, every waypoint within this [m] (the course "
                   "flight of db/course_flight.hpp); -1: the model preset's default (0.45 of its d_w), 0: not")
      ->capture_default_str()
      ->check(CLI::Range(-1.0, 10.0));
  seed->add_option("--obstacle-clearance", seed_params.obstacle_clearance_m,
                   "distance kept from the track's obstacles [m] (more than the controller's 0.2 m: room for the "
                   "rollouts)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  auto* merge = app.add_subcommand(
      "merge", "join primitive databases (e.g. generation shards) into --db without duplicates, provenance kept");
  std::vector<std::string> merge_sources;
  merge->add_option("sources", merge_sources, "databases to merge into --db (created when missing)")->required();
  CLI11_PARSE(app, argc, argv);

  try {
    if (init->parsed()) {
      db::PrimitiveStore store(path, db::OpenMode::kCreate);
      for (const auto& name : init_models) {
        const auto preset = core::findDronePreset(name);
        if (!preset) throw std::runtime_error("unknown drone preset '" + name + "'");
        store.putModel(*preset, bins);
      }
      std::printf("%s: schema version %d, models:", path.c_str(), db::kSchemaVersion);
      for (const auto& m : store.models()) std::printf(" %s", m.drone.name.c_str());
      std::printf("\n");
    } else if (import->parsed()) {
      auto raws = db::readPrimitivesJson(input);
      db::PrimitiveStore store(path, db::OpenMode::kReadWrite);
      Progress progress("import");
      const auto t0 = std::chrono::steady_clock::now();
      size_t already_there = 0;
      const auto ids = store.importAll(std::move(raws), step, std::ref(progress), &already_there);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("imported %zu primitives, %zu already there (not stored again), in %.2f s (%.0f/s)\n",
                  ids.size() - already_there, already_there, s, static_cast<double>(ids.size()) / s);
    } else if (exporter->parsed()) {
      db::PrimitiveStore store(path, db::OpenMode::kReadOnly);
      std::vector<db::Primitive> all;
      for (const auto& m : store.models()) {
        if (!model_name.empty() && m.drone.name != model_name) continue;
        for (auto id : store.ids(m.drone.name)) all.push_back(*store.get(id));
      }
      db::writePrimitivesJson(all, output);
      std::printf("exported %zu primitives to %s\n", all.size(), output.c_str());
    } else if (reindex->parsed()) {
      db::PrimitiveStore store(path, db::OpenMode::kReadWrite);
      Progress progress("reindex");
      store.reindex(reindex_model, std::ref(progress));
      const auto st = store.stats(reindex_model);
      std::printf("reindexed %lld primitives: %lld bin rows in %lld bins\n", static_cast<long long>(st.primitives),
                  static_cast<long long>(st.bin_rows), static_cast<long long>(st.bins_filled));
    } else if (query->parsed()) {
      SQLite::Database database = db::openPrimitiveDatabase(path, db::OpenMode::kReadOnly);
      const auto index = db::PrimitiveIndex::load(database);
      const core::Vec3 a = parseVec(w1, "--w1"), b = parseVec(w2, "--w2"), c = parseVec(w3, "--w3");
      if (const std::string problem = db::tripletProblem(a, b, c); !problem.empty())
        throw std::invalid_argument("--w1, --w2, --w3: " + problem + " (as the server's QueryPrimitive asks)");
      const auto r = index->query(query_model, a, b, c);
      std::printf(
          "source %s, primitive %lld, yaw %.3f rad, %zu states at %.3f s, passes w2 at state %d, w3 within %.3f m at "
          "state %d\n",
          db::toString(r.source), static_cast<long long>(r.primitive_id), r.rotation_rad, r.states.size(),
          r.time_step_s, r.w2_index, r.w3_distance_m, r.w3_index);
    } else if (stats->parsed()) {
      db::PrimitiveStore store(path, db::OpenMode::kReadOnly);
      std::printf(
          "| model | primitives | states | bins filled | bin rows | alpha_xy [m] | alpha_z [m] | range xy [m] | range "
          "z [m] |\n");
      std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
      for (const auto& m : store.models()) {
        const auto s = store.stats(m.drone.name);
        std::printf("| %s | %lld | %lld | %lld | %lld | %.2f | %.2f | %.2f | %.2f .. %.2f |\n", s.model.c_str(),
                    static_cast<long long>(s.primitives), static_cast<long long>(s.states),
                    static_cast<long long>(s.bins_filled), static_cast<long long>(s.bin_rows), s.bins.alpha_xy_m,
                    s.bins.alpha_z_m, s.range_xy_max_m, s.range_z_min_m, s.range_z_max_m);
      }
    } else if (generate->parsed()) {
      if (std::sscanf(shard.c_str(), "%d/%d", &gen.shard, &gen.shards) != 2 ||
          shard.find_first_not_of("0123456789/") != std::string::npos)
        throw std::invalid_argument("--shard must be i/n, e.g. 3/8 (got '" + shard + "')");
      const db::GenerateSummary r = db::generatePrimitives(path, gen, std::cerr);
      std::printf(
          "generate: %d stored, %d failed, %d already done, %.1f s%s\n", r.stored, r.failed, r.skipped, r.wall_s,
          r.crashed_workers ? (", " + std::to_string(r.crashed_workers) + " workers crashed (rerun to finish)").c_str()
                            : "");
      return r.crashed_workers ? 1 : 0;
    } else if (solve->parsed()) {
      const core::Track track = core::loadTrack(track_path);
      const auto preset = core::findDronePreset(solve_model);
      if (!preset) throw std::runtime_error("unknown drone preset '" + solve_model + "'");
      trajopt::TimeOptimalProblem problem = db::problemThrough(*preset, track.start, track.waypoints, solve_tolerance);
      problem.obstacles = track.obstacles;  // kept out of (docs/time-optimal.md, "Obstacles")
      problem.obstacle_clearance_m = solve_clearance;
      if (end_at_rest || solve_end == "rest") problem.end_velocity = trajopt::Vec3d{0.0, 0.0, 0.0};
      if ((solve_import || !solve_json.empty()) && track.waypoints.size() != 3)
        throw std::invalid_argument("--json and --import write a primitive, which passes exactly 3 waypoints; " +
                                    track_path + " has " + std::to_string(track.waypoints.size()) +
                                    " (--csv writes any flight)");
      std::fprintf(stderr, "solve: %s, %zu waypoints, %s, tolerance %.2f m ...\n", track.name.c_str(),
                   track.waypoints.size(), solve_model.c_str(), solve_tolerance);
      const trajopt::TimeOptimalSolution sol = trajopt::solveTimeOptimal(problem, solve_options);
      const trajopt::SolutionReport report = trajopt::checkSolution(problem, sol);
      std::printf("%s: time-optimal %.3f s (%s), checks %s, solved in %.1f s (point mass %.1f s + full model %.1f s)\n",
                  track.name.c_str(), sol.total_time_s, sol.converged ? "converged" : sol.message.c_str(),
                  report.summary().c_str(), sol.point_mass.wall_s + sol.full_model.wall_s, sol.point_mass.wall_s,
                  sol.full_model.wall_s);
      // Per segment: when each waypoint is passed, and the time from the one before.
      double previous = 0.0;
      for (size_t i = 0; i < sol.waypoint_nodes.size(); ++i) {
        const double at = sol.times[static_cast<size_t>(sol.waypoint_nodes[i])];
        std::printf("  w%zu at %.3f s (segment %.3f s)\n", i + 1, at, at - previous);
        previous = at;
      }
      if (!solve_json.empty() || solve_import) {
        if (!sol.converged || !report.passed)
          throw std::runtime_error("the flight did not converge or failed its checks: nothing written or imported");
        const db::RawPrimitive raw = db::primitiveFromSolution(
            solve_model, problem, sol,
            {db::solverName(solve_options), solve_tolerance, 0, sol.point_mass.wall_s + sol.full_model.wall_s});
        if (!solve_json.empty()) {
          db::writePrimitivesJson(std::vector<db::RawPrimitive>{raw}, solve_json);
          std::printf("wrote %s (%zu states from the state closest to w1)\n", solve_json.c_str(),
                      raw.primitive.states.size());
        }
        if (solve_import) {
          db::PrimitiveStore store(path, db::OpenMode::kReadWrite);
          const std::int64_t id = store.importPrimitive(raw, solve_step);
          std::printf("imported as primitive %lld of %s in %s\n", static_cast<long long>(id), solve_model.c_str(),
                      path.c_str());
        }
      }
      if (!solve_csv.empty()) {
        std::FILE* f = std::fopen(solve_csv.c_str(), "w");
        if (f == nullptr) throw std::runtime_error("cannot write " + solve_csv);
        std::fprintf(f, "t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,rotor1_n,rotor2_n,rotor3_n,rotor4_n\n");
        for (size_t k = 0; k < sol.states.size(); ++k) {
          const auto& x = sol.states[k];
          const auto& u = k < sol.rotor_thrusts.size() ? sol.rotor_thrusts[k] : sol.rotor_thrusts.back();
          std::fprintf(f, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f\n",
                       sol.times[k], x.position.x, x.position.y, x.position.z, x.orientation.w, x.orientation.x,
                       x.orientation.y, x.orientation.z, x.velocity.x, x.velocity.y, x.velocity.z, x.body_rate.x,
                       x.body_rate.y, x.body_rate.z, u[0], u[1], u[2], u[3]);
        }
        std::fclose(f);
      }
      return sol.converged && report.passed ? 0 : 1;
    } else if (seed->parsed()) {
      const core::Track track = core::loadTrack(seed_track);
      seed_params.course_tolerance_m =
          course_tolerance < 0.0 ? core::defaultCourseTolerance(seed_params.model) : course_tolerance;
      const auto outcomes = db::seedTrackPrimitives(path, track, seed_params, std::cerr);
      int stored = 0, there = 0, failed = 0;
      std::string course;  // the whole course's flight, when asked for
      bool course_failed = false;
      for (const auto& o : outcomes) {
        if (o.triplet == db::kCourseOutcome) {
          course = o.already_there ? "; whole course: already there (flight " + std::to_string(o.primitive_id) + ")"
                   : o.stored      ? "; whole course: flight " + std::to_string(o.primitive_id)
                                   : "; whole course: failed (" + o.reason + ")";
          course_failed = !o.stored && !o.already_there;
          continue;
        }
        (o.stored ? stored : o.already_there ? there : failed) += 1;
      }
      std::printf("seed %s: %d stored, %d already there, %d failed into %s (model %s)%s\n", track.name.c_str(), stored,
                  there, failed, path.c_str(), seed_params.model.c_str(), course.c_str());
      return failed == 0 && !course_failed ? 0 : 1;
    } else if (merge->parsed()) {
      const db::MergeSummary r = db::mergeDatabases(path, merge_sources, std::cerr);
      db::PrimitiveStore store(path, db::OpenMode::kReadOnly);
      const auto problems = store.check();
      std::printf(
          "merge: %ld primitives added, %ld already present, %ld log rows, %d models added into %s (check: %s)\n",
          r.added, r.duplicates, r.log_rows, r.models_added, path.c_str(),
          problems.empty() ? "ok" : (std::to_string(problems.size()) + " problems").c_str());
      return problems.empty() ? 0 : 1;
    } else if (check->parsed()) {
      db::PrimitiveStore store(path, db::OpenMode::kReadOnly);
      const auto problems = store.check();
      for (const auto& p : problems) std::printf("%s\n", p.c_str());
      std::printf("%s: %s\n", path.c_str(),
                  problems.empty() ? "ok" : (std::to_string(problems.size()) + " problems").c_str());
      return problems.empty() ? 0 : 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mppi-db: %s\n", e.what());
    return 1;
  }
  return 0;
}
