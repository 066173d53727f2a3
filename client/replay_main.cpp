// mppi-replay: streams the states of a recorded flight (an mppi-sim CSV log) to mppi-server and
// reports the round-trip latency and how far the server's commands are from the recorded ones.
// With the same server, settings and seed the commands come back identical: the controller is
// deterministic for a seed, so a replay checks a deployment against a recorded reference.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "client/control_client.hpp"
#include "client/flight_meta.hpp"
#include "client/latency_stats.hpp"
#include "core/drone_model.hpp"
#include "core/settings_flags.hpp"
#include "core/track.hpp"
#include "proto/wire/wire.hpp"

namespace {

using namespace mppi;

const char* const kColumns[] = {"t_s", "sequence", "px", "py", "pz", "qw", "qx", "qy", "qz", "vx", "vy", "vz",
                                "wx", "wy", "wz", "thrust_cmd_n", "wx_cmd", "wy_cmd", "wz_cmd"};
constexpr int kColumnCount = sizeof(kColumns) / sizeof(kColumns[0]);

struct Row {
  double v[kColumnCount];
  bool failsafe = false;  ///< the recording flew its failsafe here, not the server's command
};

std::vector<std::string> splitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  return cells;
}

std::vector<Row> readLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = splitCells(line);
  for (int c = 0; c < kColumnCount; ++c)
    if (c >= static_cast<int>(header.size()) || header[c] != kColumns[c])
      throw std::runtime_error(path + ": not an mppi-sim log (header column " + std::to_string(c) + " should be " +
                               kColumns[c] + ")");
  const auto failsafe_at = std::find(header.begin(), header.end(), "failsafe") - header.begin();
  std::vector<Row> rows;
  long number = 1;
  while (std::getline(in, line)) {
    ++number;
    const std::vector<std::string> cells = splitCells(line);
    // Every row as long as the header: a row of a killed recording is torn (it was replayed).
    if (cells.size() < header.size())
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + std::to_string(cells.size()) + " of " +
                               std::to_string(header.size()) +
                               " columns (a torn last row of a killed recording? "
                               "delete it)");
    Row r{};
    for (int c = 0; c < kColumnCount; ++c) {
      try {
        r.v[c] = std::stod(cells[c]);
      } catch (const std::exception&) {
        throw std::runtime_error(path + ":" + std::to_string(number) + ": '" + cells[c] + "' is not a number");
      }
    }
    r.failsafe = failsafe_at < static_cast<long>(cells.size()) && cells[failsafe_at] == "1";
    rows.push_back(r);
  }
  if (rows.empty()) throw std::runtime_error(path + ": no samples");
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mppi-replay: replay a recorded flight's states through mppi-server, report latency and command drift"};
  std::string server = "127.0.0.1:50051", log_path, track_path, preset = "thesis-sim";  // preset: without a meta file
  std::uint64_t seed = 1;
  bool realtime = false;
  app.add_option("--server", server, "mppi-server address")->capture_default_str();
  app.add_option("--log", log_path, "mppi-sim CSV log of the flight")->required()->check(CLI::ExistingFile);
  // Track, preset and seed default to the recording's own, from the <log>.meta.json mppi-sim
  // wrote beside it; given flags win (a log recorded elsewhere needs them).
  CLI::Option* track_flag =
      app.add_option("--track", track_path, "the flight's track JSON (default: the recording's, from <log>.meta.json)")
          ->check(CLI::ExistingFile);
  CLI::Option* preset_flag = app.add_option(
      "--preset", preset,
      "drone preset of the recording (" + core::dronePresetNames() + "; default: the recording's, else thesis-sim)");
  CLI::Option* seed_flag =
      app.add_option("--seed", seed, "noise seed of the recording (its run number; default: the recording's, else 1)");
  app.add_flag("--realtime", realtime, "send at the recorded rate instead of as fast as answered");
  // The recording's settings, as mppi-sim was given them (--seed is the run number above).
  core::MppiSettings settings;
  const auto setting_flags = core::addSettingFlags(app, settings, "Controller settings of the recording", {"seed"});
  CLI11_PARSE(app, argc, argv);
  const std::vector<std::string> overrides = core::givenSettings(setting_flags);

  std::vector<Row> rows;
  v1::SessionConfig config;
  try {
    rows = readLog(log_path);
    const std::string meta_path = client::metaPathFor(log_path);
    std::optional<client::RecordedFlight> recorded;
    if (std::filesystem::exists(meta_path)) recorded = client::readRecordedFlight(meta_path);
    std::optional<core::Track> track;
    if (track_flag->count() > 0) {
      track = core::loadTrack(track_path);
    } else if (recorded) {
      track = recorded->track;
      track_path = meta_path;
    } else {
      throw std::runtime_error("--track is needed: " + meta_path + " (written by mppi-sim --csv-dir) is not there");
    }
    if (recorded && preset_flag->count() == 0) {
      if (recorded->preset.empty())
        throw std::runtime_error(log_path +
                                 " was flown with a model sent whole (--airframe), not a preset: give --preset");
      preset = recorded->preset;
    }
    if (recorded && seed_flag->count() == 0) seed = recorded->seed;
    // A flag that contradicts the recording is used (a what-if replay), but said: the drift it
    // then reports is the flag's, not the deployment's.
    if (recorded && preset_flag->count() > 0 && !recorded->preset.empty() && preset != recorded->preset)
      std::fprintf(stderr, "mppi-replay: note: --preset %s, the recording flew %s\n", preset.c_str(),
                   recorded->preset.c_str());
    if (recorded && seed_flag->count() > 0 && seed != recorded->seed)
      std::fprintf(stderr, "mppi-replay: note: --seed %llu, the recording flew seed %llu\n",
                   static_cast<unsigned long long>(seed), static_cast<unsigned long long>(recorded->seed));
    const auto same_point = [](const core::Vec3& a, const core::Vec3& b) { return core::squaredNorm(a - b) == 0.0f; };
    if (recorded && track_flag->count() > 0 &&
        !std::equal(track->waypoints.begin(), track->waypoints.end(), recorded->track.waypoints.begin(),
                    recorded->track.waypoints.end(), same_point))
      std::fprintf(stderr, "mppi-replay: note: --track %s has other waypoints than the recording's\n",
                   track_path.c_str());
    if (recorded && !overrides.empty())
      std::fprintf(stderr, "mppi-replay: note: %zu setting flag(s) given over the recording's settings\n",
                   overrides.size());
    std::fprintf(stderr, "mppi-replay: %s on track %s (%s), preset %s, seed %llu\n", log_path.c_str(),
                 track->name.c_str(), track_path.c_str(), preset.c_str(), static_cast<unsigned long long>(seed));
    client::SessionRequest request;  // as mppi-sim asked for the recorded session
    request.preset = preset;
    request.client_name = "mppi-replay";
    request.settings = settings;
    request.settings.seed = seed;
    request.overrides = overrides;
    request.overrides.push_back("seed");
    request.waypoints = track->waypoints;
    request.obstacles = track->obstacles;  // they shape the commands (Eq. 5.1)
    config = client::sessionConfig(request);
    if (recorded && recorded->session_settings) {
      // Every setting as the server resolved it for the recording, so the replay does not depend
      // on this server's defaults or on the flags mppi-sim was given; flags given here win.
      v1::ControllerSettings settings_sent = *recorded->session_settings;
      settings_sent.MergeFrom(config.settings());
      *config.mutable_settings() = settings_sent;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mppi-replay: %s\n", e.what());
    return 2;
  }
  grpc::Status status;
  auto stream = client::ControlStream::open(client::connect(server), config, nullptr, &status);
  if (!stream) {
    std::fprintf(stderr, "mppi-replay: %s\n", status.error_message().c_str());
    return 1;
  }
  // Each row holds a state as it was sent and the command that answered it.
  std::vector<double> rtt, thrust_drift, rate_drift;
  long failsafe_rows = 0;
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < rows.size(); ++i) {
    const double* rec = rows[i].v;
    auto f = [rec](int c) { return static_cast<float>(rec[c]); };
    core::State x;
    x.position = {f(2), f(3), f(4)};
    x.orientation = core::Quat{f(5), f(6), f(7), f(8)};  // as sent: the server normalizes it, as then
    x.velocity = {f(9), f(10), f(11)};
    x.body_rate = {f(12), f(13), f(14)};
    const v1::DroneState s =
        wire::stateMessage(x, static_cast<std::uint64_t>(rec[1]), static_cast<std::int64_t>(std::llround(rec[0] * 1e9)));
    if (realtime) std::this_thread::sleep_until(start + std::chrono::duration<double>(rec[0]));
    const auto t0 = std::chrono::steady_clock::now();
    if (!stream->send(s)) break;
    const auto cmd = stream->receive(std::chrono::seconds(2));
    if (!cmd) {  // the server's reason, when it ended the session (it was not said)
      const grpc::Status end = stream->close();
      std::fprintf(stderr, "mppi-replay: no command for sample %zu: %s\n", i,
                   end.ok() ? "none within 2 s"
                            : (end.error_message() + " (code " + std::to_string(end.error_code()) + ")").c_str());
      return 1;
    }
    rtt.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (rows[i].failsafe) {  // the recorded command is the client's failsafe: nothing to compare
      ++failsafe_rows;
      continue;
    }
    thrust_drift.push_back(std::abs(cmd->collective_thrust_n() - rec[15]));
    rate_drift.push_back(std::max({std::abs(cmd->body_rate_rad_s().x() - rec[16]),
                                   std::abs(cmd->body_rate_rad_s().y() - rec[17]),
                                   std::abs(cmd->body_rate_rad_s().z() - rec[18])}));
  }
  stream->close();
  std::printf("replayed %zu states: round trip p50 %.0f us p99 %.0f us; command drift from the recording: "
              "thrust max %.3g N (p50 %.3g), body rate max %.3g rad/s (p50 %.3g); %ld failsafe rows not compared\n",
              rtt.size(), 1e6 * client::percentile(rtt, 50), 1e6 * client::percentile(rtt, 99),
              client::percentile(thrust_drift, 100), client::percentile(thrust_drift, 50),
              client::percentile(rate_drift, 100), client::percentile(rate_drift, 50), failsafe_rows);
  return 0;
}
