// mppi-experiment: the thesis's flight experiments in one command (issue 11). Flies tracks x
// variants x runs against mppi-server as parallel sessions in lockstep, solves each track's
// time-optimal flight for comparison, and writes experiment.md, runs.csv, paths.csv,
// references.csv and time_optimal.csv into --out (mppi-plot experiment draws the figures).
#include <grpcpp/grpcpp.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "client/mission_client.hpp"
#include "core/data_files.hpp"
#include "core/drone_model.hpp"
#include "core/settings_flags.hpp"
#include "db/trajopt/time_optimal_solver.hpp"
#include "mppi/v1/primitives.grpc.pb.h"
#include "proto/wire/wire.hpp"
#include "sim_client/experiment.hpp"
#include "sim_client/plant_flags.hpp"

namespace {

using namespace mppi;
namespace fs = std::filesystem;

/// A one-line progress bar on a terminal, a line per tenth otherwise (logs stay short).
class ProgressBar {
 public:
  explicit ProgressBar(std::string what) : what_(std::move(what)), tty_(isatty(STDERR_FILENO) != 0) {}
  void update(int done, int total) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = done > 0 ? elapsed * (total - done) / done : 0.0;
    const int width = 30, filled = total ? width * done / total : width;
    if (tty_) {
      std::fprintf(stderr, "\r%s [%s%s] %d/%d, %.0f s, %.0f s left ", what_.c_str(), std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), done, total, elapsed, eta);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (done == total || done * 10 / total != (done - 1) * 10 / total) {
      std::fprintf(stderr, "%s: %d/%d runs, %.0f s, %.0f s left\n", what_.c_str(), done, total, elapsed, eta);
    }
  }

 private:
  std::string what_;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

sim::TimeOptimal solveTrack(const core::Track& track, const core::DroneParameters& drone, double tolerance_m,
                            double max_seconds) {
  trajopt::TimeOptimalProblem problem;
  problem.obstacles = track.obstacles;  // kept out of with the controller's default clearance
  problem.drone = drone;
  problem.start.position = core::castVec<double>(track.start);
  for (const core::Vec3& w : track.waypoints) problem.waypoints.push_back(core::castVec<double>(w));
  problem.tolerance_m = tolerance_m;
  trajopt::SolverOptions options;
  options.max_cpu_seconds = max_seconds;
  const trajopt::TimeOptimalSolution sol = trajopt::solveTimeOptimal(problem, options);
  if (!sol.converged) return {std::nullopt, "n/a (" + sol.message + ")"};
  return {sol.total_time_s, "solved in " + std::to_string(sol.point_mass.wall_s + sol.full_model.wall_s) + " s"};
}

/// Figure 5.5's data: the primitive the server's index returns for every waypoint triplet of the
/// track (what the primitive reference queries as the drone passes w_i), in the world frame.
std::string referencesCsv(const std::shared_ptr<grpc::Channel>& channel, const core::Track& track,
                          const std::string& model, std::string* note) {
  auto stub = v1::PrimitiveService::NewStub(channel);
  std::string csv;
  char buf[256];
  for (size_t i = 0; i + 2 < track.waypoints.size(); ++i) {
    v1::QueryPrimitiveRequest request;
    request.set_model(model);
    wire::toProto(track.waypoints[i], request.mutable_w1_m());
    wire::toProto(track.waypoints[i + 1], request.mutable_w2_m());
    wire::toProto(track.waypoints[i + 2], request.mutable_w3_m());
    v1::QueryPrimitiveResponse response;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    const grpc::Status status = stub->QueryPrimitive(&context, request, &response);
    if (!status.ok()) {
      *note = "no references for " + track.name + ": " + status.error_message();
      return {};
    }
    const auto& traj = response.trajectory();
    for (unsigned k = 0; k < traj.sample_count(); ++k) {
      std::snprintf(buf, sizeof buf, "%s,%zu,%s,%lld,%.3f,%.3f,%.3f,%.3f,%.3f\n", track.name.c_str(), i,
                    v1::PrimitiveSource_Name(response.source()).c_str(), static_cast<long long>(traj.primitive_id()),
                    k * traj.time_step_s(), traj.states(13 * static_cast<int>(k)),
                    traj.states(13 * static_cast<int>(k) + 1), traj.states(13 * static_cast<int>(k) + 2),
                    response.w3_distance_m());
      csv += buf;
    }
  }
  return csv;
}

void writeFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

/// mppi-plot beside this executable (the build tree, an install), else the one on PATH.
std::string plotTool(const char* argv0) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const fs::path beside = (ec ? fs::path(argv0).parent_path() : self.parent_path()) / "mppi-plot";
  return fs::exists(beside) ? beside.string() : "mppi-plot";
}

/// `mppi-plot experiment OUT`, its output on stderr (stdout holds the tables). The figures are an
/// extra: without matplotlib or mppi-plot the tables stay and a line says so.
void drawPlots(const char* argv0, const std::string& out_dir) {
  std::string tool = plotTool(argv0), what = "experiment", dir = out_dir;
  char* args[] = {tool.data(), what.data(), dir.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = -1;
  int status = 1;
  const bool ran = posix_spawnp(&pid, tool.c_str(), &actions, nullptr, args, environ) == 0 &&
                   waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  posix_spawn_file_actions_destroy(&actions);
  if (!ran)
    std::fprintf(stderr, "mppi-experiment: no figures drawn (mppi-plot failed or is missing; --no-plots skips it)\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mppi-experiment: the thesis's flight experiments (Tables 5.3-5.5, Fig. 5.5, 5.6, 5.8, 5.9) against "
      "mppi-server.\n"
      "Flies every track under every variant --runs times (parallel sessions, lockstep), and writes the Table 5.3\n"
      "columns with the time-optimal flight time and lap ratio to OUT/experiment.md (and stdout), per-run rows to\n"
      "OUT/runs.csv, paths and retrieved primitives, and their figures (mppi-plot experiment OUT). The server needs\n"
      "--primitive-db."};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string server = "127.0.0.1:50051", variants = "linear,primitive,primitive-position,primitive-repeat-last";
  std::string out_dir = "experiment-out";
  // Without --track: the shipped evaluation tracks and obstacle scenarios, found from any folder.
  const std::vector<std::string> default_tracks = {"eval-1.json", "eval-2.json",           "eval-3.json",
                                                   "eval-4.json", "obstacles-slalom.json", "obstacles-pillar.json"};
  std::vector<std::string> track_files;
  sim::ExperimentPlan plan;
  plan.parallel = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool skip_time_optimal = false;
  double solver_max_s = 120.0;
  int path_stride = 2;
  bool no_plots = false;
  app.add_option("--server", server, "mppi-server address")->capture_default_str();
  app.add_option("--track", track_files,
                 "track JSON files (obstacles in a file are flown and counted); default: data/tracks/eval-1..4.json, "
                 "obstacles-slalom.json, obstacles-pillar.json")
      ->check(CLI::ExistingFile);
  app.add_option("--variants", variants,
                 "comma-separated: linear, primitive, primitive-position, primitive-repeat-last")
      ->capture_default_str();
  app.add_option("--runs", plan.runs, "runs per track and variant (the thesis: 100)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--noise-seed", plan.first_seed, "noise seed of the first run")->capture_default_str();
  app.add_option("--parallel", plan.parallel, "sessions in flight at once (default: this machine's threads)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  app.add_option("--preset", plan.base.preset, "drone preset (" + core::dronePresetNames() + ")")
      ->capture_default_str();
  app.add_option("--backend", plan.base.backend, "server backend for these sessions (empty: server default)");
  app.add_option("--out", out_dir, "folder for experiment.md, runs.csv, paths.csv, references.csv")
      ->capture_default_str();
  app.add_flag("--no-time-optimal", skip_time_optimal, "skip the time-optimal solves (db/trajopt, a few s per track)");
  app.add_option("--solver-max-seconds", solver_max_s, "IPOPT's CPU limit per stage of a time-optimal solve")
      ->capture_default_str();
  app.add_option("--path-stride", path_stride, "paths.csv keeps every n-th step")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  bool prepare_missions = false;
  client::addPrepareMissionFlag(app, prepare_missions);
  app.add_flag("--no-plots", no_plots, "do not draw the figures (mppi-plot, beside this executable or on PATH)");
  sim::PlantFlags plant_flags;
  sim::addPlantFlags(app, plant_flags);
  const auto setting_flags =
      core::addSettingFlags(app, plan.base.settings,
                            "Controller settings for every variant (unset: the server's defaults, or a drone preset's "
                            "own where shown; a variant's own changes win)",
                            {"seed"});
  std::string settings_preset;
  core::addSettingsPresetFlag(app, settings_preset);
  CLI11_PARSE(app, argc, argv);
  plan.base.overrides = core::resolveSettings(settings_preset, setting_flags, plan.base.settings, {"seed"});
  plan.base.record_path = true;

  try {
    plan.variants = sim::selectVariants(variants);
    plan.base.plant = sim::plantOptions(plant_flags, plan.base.preset, &plan.base.model);
    if (track_files.empty())
      for (const auto& name : default_tracks) track_files.push_back(core::shippedDataFile("tracks/" + name));
    for (const auto& f : track_files) plan.tracks.push_back(core::loadTrack(f));
    fs::create_directories(out_dir);
  } catch (const std::exception& e) {
    std::cerr << "mppi-experiment: " << e.what() << "\n";
    return 2;
  }
  // The time-optimal flight is the session model's: the preset's, or the airframe file's.
  const auto drone = plan.base.model ? plan.base.model : core::findDronePreset(plan.base.preset);
  if (!drone) {
    std::cerr << "mppi-experiment: unknown drone preset '" << plan.base.preset << "'\n";
    return 2;
  }

  std::vector<sim::TimeOptimal> optimal(plan.tracks.size(), {std::nullopt, "skipped"});
  std::string optimal_csv = "track,time_optimal_s,note\n";
  // d_w, the flights' "passed": the session's own (a flag), else the preset's as the server resolves it
  // (the x500's Table 5.7 has 1 m), else the default.
  auto channel = client::connect(server);
  // Fail before the time-optimal solves and the sessions, each of which would wait in turn.
  if (!channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(5))) {
    std::cerr << "mppi-experiment: no server reachable at " << server
              << " within 5 s (start one: mppi-server --primitive-db data/primitives.db)\n";
    return 1;
  }
  double tolerance = plan.base.settings.costs.waypoint.radius_m;
  const bool radius_given = std::find(plan.base.overrides.begin(), plan.base.overrides.end(), "waypoint_radius_m") !=
                            plan.base.overrides.end();
  if (!radius_given && !plan.base.model && !skip_time_optimal) {
    v1::GetCapabilitiesResponse caps;
    if (client::getCapabilities(*channel, &caps).ok() && caps.preset_settings().count(plan.base.preset) > 0)
      tolerance = caps.preset_settings().at(plan.base.preset).waypoint_radius_m();
  }
  for (size_t t = 0; t < plan.tracks.size() && !skip_time_optimal; ++t) {
    std::fprintf(stderr, "time-optimal flight of %s (tolerance %.2f m) ...\n", plan.tracks[t].name.c_str(), tolerance);
    optimal[t] = solveTrack(plan.tracks[t], *drone, tolerance, solver_max_s);
    optimal_csv += plan.tracks[t].name + "," + (optimal[t].time_s ? std::to_string(*optimal[t].time_s) : "") + "," +
                   optimal[t].note + "\n";
  }

  if (prepare_missions && !client::prepareMissions(*channel, plan.tracks, plan.base.preset, std::cerr)) return 1;

  ProgressBar bar("flights");
  std::fprintf(stderr, "%zu tracks x %zu variants x %d runs, %d sessions at once, against %s\n", plan.tracks.size(),
               plan.variants.size(), plan.runs, plan.parallel, server.c_str());
  const auto records = sim::runExperiment(channel, plan, [&](int done, int total) { bar.update(done, total); });

  std::string references = "track,first_waypoint,source,primitive_id,t_s,x,y,z,w3_miss_m\n", note;
  for (const auto& track : plan.tracks) references += referencesCsv(channel, track, plan.base.preset, &note);
  if (!note.empty()) std::fprintf(stderr, "mppi-experiment: %s\n", note.c_str());

  const std::string md = sim::experimentMarkdown(plan, records, optimal);
  int failed = 0;
  for (const auto& r : records)
    if (!r.ran) {
      if (failed++ == 0) std::fprintf(stderr, "mppi-experiment: a session failed: %s\n", r.error.c_str());
    }
  try {
    writeFile(fs::path(out_dir) / "experiment.md", md);
    writeFile(fs::path(out_dir) / "runs.csv", sim::experimentRunsCsv(plan, records));
    writeFile(fs::path(out_dir) / "paths.csv", sim::experimentPathsCsv(plan, records, path_stride));
    writeFile(fs::path(out_dir) / "references.csv", references);
    writeFile(fs::path(out_dir) / "time_optimal.csv", optimal_csv);
    fs::create_directories(fs::path(out_dir) / "tracks");  // the plots draw waypoints and obstacles from these
    for (const auto& track : plan.tracks)
      core::saveTrack(track, (fs::path(out_dir) / "tracks" / (track.name + ".json")).string());
  } catch (const std::exception& e) {
    std::cerr << "mppi-experiment: " << e.what() << "\n";
    return 1;
  }
  std::printf("%s", md.c_str());
  std::fprintf(stderr, "wrote %s/{experiment.md,runs.csv,paths.csv,references.csv,time_optimal.csv}\n",
               out_dir.c_str());
  if (!no_plots) drawPlots(argv[0], out_dir);
  return failed ? 1 : 0;
}
