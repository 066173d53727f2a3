// mppi-replay: streams the states of a recorded flight (an mppi-sim CSV log) to mppi-server and
// reports the round-trip latency and how far the server's commands are from the recorded ones.
// With the same server, settings and seed the commands come back identical: the controller is
// deterministic for a seed, so a replay checks a deployment against a recorded reference.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "client/control_client.hpp"
#include "client/latency_stats.hpp"

namespace {

using namespace mppi;

const char* const kColumns[] = {"t_s", "sequence", "px", "py", "pz", "qw", "qx", "qy", "qz", "vx", "vy", "vz",
                                "wx", "wy", "wz", "thrust_cmd_n", "wx_cmd", "wy_cmd", "wz_cmd"};
constexpr int kColumnCount = sizeof(kColumns) / sizeof(kColumns[0]);

struct Row {
  double v[kColumnCount];
};

std::vector<Row> readLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  std::getline(in, line);
  for (int c = 0; c < kColumnCount; ++c) {
    if (line.rfind(kColumns[c], 0) != 0) throw std::runtime_error(path + ": not an mppi-sim log (header column " + std::to_string(c) + " should be " + kColumns[c] + ")");
    line = line.substr(std::min(line.size(), std::string(kColumns[c]).size() + 1));
  }
  std::vector<Row> rows;
  long number = 1;
  while (std::getline(in, line)) {
    ++number;
    std::stringstream ss(line);
    Row r{};
    std::string cell;
    for (int c = 0; c < kColumnCount; ++c) {
      if (!std::getline(ss, cell, ',')) throw std::runtime_error(path + ":" + std::to_string(number) + ": too few columns");
      try {
        r.v[c] = std::stod(cell);
      } catch (const std::exception&) {
        throw std::runtime_error(path + ":" + std::to_string(number) + ": '" + cell + "' is not a number");
      }
    }
    rows.push_back(r);
  }
  if (rows.empty()) throw std::runtime_error(path + ": no samples");
  return rows;
}

void set(v1::Vector3* out, double x, double y, double z) {
  out->set_x(x);
  out->set_y(y);
  out->set_z(z);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mppi-replay: replay a recorded flight's states through mppi-server, report latency and command drift"};
  std::string server = "127.0.0.1:50051", log_path, track_path, preset = "thesis-sim";
  std::uint64_t seed = 1;
  bool realtime = false;
  app.add_option("--server", server, "mppi-server address")->capture_default_str();
  app.add_option("--log", log_path, "mppi-sim CSV log of the flight")->required()->check(CLI::ExistingFile);
  app.add_option("--track", track_path, "the flight's track JSON (mppi-sim --save-track)")->required()->check(CLI::ExistingFile);
  app.add_option("--preset", preset, "drone preset of the recording")->capture_default_str();
  app.add_option("--seed", seed, "noise seed of the recording (its run number)")->capture_default_str();
  app.add_flag("--realtime", realtime, "send at the recorded rate instead of as fast as answered");
  CLI11_PARSE(app, argc, argv);

  std::vector<Row> rows;
  v1::SessionConfig config;
  try {
    rows = readLog(log_path);
    std::ifstream in(track_path);
    const nlohmann::json track = nlohmann::json::parse(in);
    for (const auto& w : track.at("waypoints")) set(config.add_waypoints_m(), w.at(0), w.at(1), w.at(2));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mppi-replay: %s\n", e.what());
    return 2;
  }
  config.set_preset(preset);
  config.set_client_name("mppi-replay");
  config.mutable_settings()->set_seed(seed);
  grpc::Status status;
  auto stream = client::ControlStream::open(client::connect(server), config, nullptr, &status);
  if (!stream) {
    std::fprintf(stderr, "mppi-replay: %s\n", status.error_message().c_str());
    return 1;
  }
  // Each row holds a state as it was sent and the command that answered it.
  std::vector<double> rtt, thrust_drift, rate_drift;
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < rows.size(); ++i) {
    const double* prev = rows[i].v;
    const double* rec = rows[i].v;
    v1::DroneState s;
    s.set_sequence(static_cast<std::uint64_t>(rec[1]));
    s.set_stamp_ns(static_cast<std::int64_t>(std::llround(prev[0] * 1e9)));
    set(s.mutable_position_m(), prev[2], prev[3], prev[4]);
    auto* q = s.mutable_orientation();
    const double n = std::sqrt(prev[5] * prev[5] + prev[6] * prev[6] + prev[7] * prev[7] + prev[8] * prev[8]);
    q->set_w(prev[5] / n);
    q->set_x(prev[6] / n);
    q->set_y(prev[7] / n);
    q->set_z(prev[8] / n);
    set(s.mutable_velocity_m_s(), prev[9], prev[10], prev[11]);
    set(s.mutable_body_rate_rad_s(), prev[12], prev[13], prev[14]);
    if (realtime) std::this_thread::sleep_until(start + std::chrono::duration<double>(prev[0]));
    const auto t0 = std::chrono::steady_clock::now();
    if (!stream->send(s)) break;
    const auto cmd = stream->receive(std::chrono::seconds(2));
    if (!cmd) {
      std::fprintf(stderr, "mppi-replay: no command for sample %zu\n", i);
      return 1;
    }
    rtt.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    thrust_drift.push_back(std::abs(cmd->collective_thrust_n() - rec[15]));
    rate_drift.push_back(std::max({std::abs(cmd->body_rate_rad_s().x() - rec[16]),
                                   std::abs(cmd->body_rate_rad_s().y() - rec[17]),
                                   std::abs(cmd->body_rate_rad_s().z() - rec[18])}));
  }
  stream->close();
  std::printf("replayed %zu states: round trip p50 %.0f us p99 %.0f us; command drift from the recording: "
              "thrust max %.3g N (p50 %.3g), body rate max %.3g rad/s (p50 %.3g)\n",
              rtt.size(), 1e6 * client::percentile(rtt, 50), 1e6 * client::percentile(rtt, 99),
              client::percentile(thrust_drift, 100), client::percentile(thrust_drift, 50),
              client::percentile(rate_drift, 100), client::percentile(rate_drift, 50));
  return 0;
}
