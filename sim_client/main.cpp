// mppi-sim: the ideal simulator (or the realistic plant, --plant realistic) flying generated or file tracks through mppi-server, with the
// thesis Table 5.3 statistics, latency figures and CSV logs.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "client/mission_client.hpp"
#include "core/drone_model.hpp"
#include "core/settings_flags.hpp"
#include "sim_client/flight_runner.hpp"
#include "sim_client/interrupt.hpp"
#include "sim_client/plant_flags.hpp"

int main(int argc, char** argv) {
  using namespace mppi;
  CLI::App app{"mppi-sim: fly a simulated drone through 3D waypoints, controlled by mppi-server"};
  // A flag given twice takes its last value, so wrappers (scripts/demo.sh) can set defaults
  // that a user's own flags override.
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string server = "127.0.0.1:50051";
  std::vector<std::string> track_files;
  core::TrackGeneratorParams gen;
  std::uint64_t track_seed = 1;
  int tracks = 1;
  int runs = 1;
  std::uint64_t first_noise_seed = 1;
  std::string csv_dir, save_track;
  double command_timeout_ms = 200.0;
  bool require_success = false;
  sim::FlightOptions options;

  app.add_option("--server", server, "mppi-server address")->capture_default_str();
  app.add_option("--track", track_files, "track JSON file(s) {\"start\": [x,y,z], \"waypoints\": [[x,y,z],...]}")
      ->check(CLI::ExistingFile);
  app.add_option("--waypoints", gen.waypoints, "generated track: number of waypoints")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  app.add_option("--r-min", gen.r_min_m, "generated track: min distance between waypoints [m]")->capture_default_str();
  app.add_option("--r-max", gen.r_max_m, "generated track: max distance between waypoints [m]")->capture_default_str();
  app.add_option("--track-seed", track_seed, "generated track: seed of the first track")->capture_default_str();
  app.add_option("--tracks", tracks, "generated tracks to fly (seeds track-seed, track-seed+1, ...)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--runs", runs, "flights per track, each with a different noise seed")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--noise-seed", first_noise_seed, "noise seed of the first run")->capture_default_str();
  app.add_option("--preset", options.preset, "drone preset (" + core::dronePresetNames() + ")")->capture_default_str();
  app.add_option("--backend", options.backend, "server backend for these sessions (empty: server default)");
  app.add_option("--max-time", options.max_time_s, "flight time limit [s] (0: from the path length)");
  app.add_option("--command-timeout-ms", command_timeout_ms,
                 "with --realtime: wall-clock wait for a command before the failsafe (lockstep waits up to 30 s)")
      ->capture_default_str();
  app.add_flag("--realtime", options.realtime,
               "pace the loop at the control period, late commands are stale (default: lockstep, simulated time waits "
               "for each command)");
  app.add_option("--csv-dir", csv_dir, "write one CSV log per flight into this folder");
  app.add_option("--save-track", save_track, "write the (first) track as JSON");
  app.add_option("--max-tilt-deg", options.max_tilt_deg, "a flight tilted past this [deg] ...")
      ->capture_default_str()
      ->check(CLI::Range(1.0f, 180.0f));
  app.add_option("--max-tilt-s", options.max_tilt_s, "... for longer than this [s] has crashed (tumbling)")
      ->capture_default_str()
      ->check(CLI::Range(0.0f, 1e4f));
  bool prepare_missions = false;
  client::addPrepareMissionFlag(app, prepare_missions);
  app.add_flag("--require-success", require_success, "exit 1 unless every run passes every waypoint");
  std::string tls_ca, tls_cert, tls_key, token_file;
  app.add_option("--tls-ca", tls_ca, "PEM CA that signed the server's certificate: connect with TLS")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-cert", tls_cert, "PEM client certificate chain (mTLS), with --tls-key")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", tls_key, "PEM client private key")->check(CLI::ExistingFile);
  app.add_option("--token-file", token_file,
                 "file whose first line is the bearer token sent with every call (needs --tls-ca)")
      ->check(CLI::ExistingFile);
  sim::PlantFlags plant_flags;
  sim::addPlantFlags(app, plant_flags);
  // The seed is per run (--noise-seed); every other setting can be sent to the server.
  const auto setting_flags = core::addSettingFlags(
      app, options.settings,
      "Controller settings for the sessions (unset: the server's defaults, or a drone preset's own where shown)",
      {"seed"});
  std::string settings_preset;
  core::addSettingsPresetFlag(app, settings_preset);
  CLI11_PARSE(app, argc, argv);

  options.overrides = core::resolveSettings(settings_preset, setting_flags, options.settings, {"seed"});
  options.command_timeout = std::chrono::microseconds(static_cast<long>(command_timeout_ms * 1000.0));

  std::vector<core::Track> all;
  try {
    options.plant = sim::plantOptions(plant_flags, options.preset, &options.model);
    for (const auto& f : track_files) all.push_back(core::loadTrack(f));
    if (track_files.empty())
      for (int i = 0; i < tracks; ++i)
        all.push_back(core::generateTrack(gen, track_seed + static_cast<std::uint64_t>(i)));
    if (!csv_dir.empty()) std::filesystem::create_directories(csv_dir);
    if (!save_track.empty()) core::saveTrack(all.front(), save_track);
  } catch (const std::exception& e) {
    std::cerr << "mppi-sim: " << e.what() << "\n";
    return 2;
  }

  client::ChannelSecurity security;
  try {
    security = client::loadChannelSecurity(tls_ca, tls_cert, tls_key, token_file);
  } catch (const std::exception& e) {
    std::cerr << "mppi-sim: " << e.what() << "\n";
    return 2;
  }
  auto channel = client::connect(server, false, security);
  sim::stopOnSignals();  // Ctrl-C ends the flight at a whole step (its CSV row complete)
  if (prepare_missions && !client::prepareMissions(*channel, all, options.preset, std::cerr)) return 1;
  std::string table = sim::summaryHeader();
  std::vector<sim::FlightResult> everything;
  std::string last_note;  // the server's note (e.g. no primitives: the linear fallback), said once
  bool all_ok = true;
  for (const auto& track : all) {
    std::vector<sim::FlightResult> results;
    for (int r = 0; r < runs; ++r) {
      const std::uint64_t seed = first_noise_seed + static_cast<std::uint64_t>(r);
      if (!csv_dir.empty()) options.csv_path = csv_dir + "/" + track.name + "-run" + std::to_string(seed) + ".csv";
      sim::FlightResult res;
      std::string error;
      if (!sim::flyTrack(channel, track, options, seed, &res, &error)) {
        std::cerr << "mppi-sim: " << track.name << " run " << seed << ": " << error << "\n";
        return sim::stopRequested() ? 130 : 1;  // 128 + SIGINT, as a shell reports Ctrl-C
      }
      if (!res.server_note.empty() && res.server_note != last_note)
        std::fprintf(stderr, "mppi-sim: server: %s\n", res.server_note.c_str());
      last_note = res.server_note;
      char resumed[96] = "";
      if (res.failovers > 0)
        std::snprintf(resumed, sizeof resumed, ", resumed on another server %d time(s) (longest %.0f ms)", res.failovers,
                      res.longest_resume_s * 1e3);
      std::fprintf(stderr, "%s run %llu: %d/%d waypoints, %.2f m in %.2f s, speed %.2f (max %.2f) m/s%s%s%s\n",
                   track.name.c_str(), static_cast<unsigned long long>(seed), res.waypoints_passed, res.waypoints_total,
                   res.distance_m, res.time_s, res.speed_mean_m_s, res.speed_max_m_s,
                   res.failsafe_steps ? (" failsafe steps " + std::to_string(res.failsafe_steps)).c_str() : "",
                   res.crash.empty() ? "" : (" CRASHED (" + res.crash + ")").c_str(), resumed);
      all_ok = all_ok && res.success;
      results.push_back(res);
      everything.push_back(std::move(res));
    }
    table += sim::summaryRow(track.name, results);
  }
  std::cout << table << sim::latencyLine(everything) << "\n";
  return require_success && !all_ok ? 1 : 0;
}
