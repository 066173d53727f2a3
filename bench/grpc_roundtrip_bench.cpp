// Stream round trip on loopback: state out -> command back, and the part of it beyond the
// server's solve time. Starts the service in-process (or targets --server ADDR), flies hover
// steps in lockstep and prints p50/p90/p99 as a markdown table.
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <thread>

#include "client/control_client.hpp"
#include "sim_client/flight_stats.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/control_service.hpp"
#include "tests/support/loopback_server.hpp"

int main(int argc, char** argv) {
  using namespace mppi;
  CLI::App app{"grpc_roundtrip_bench: control-stream latency beyond the solve on loopback"};
  std::string server;
  int steps = 5000, rollouts = 512, horizon = 20;
  app.add_option("--server", server, "address of a running mppi-server (default: in-process)");
  app.add_option("--steps", steps, "states per measurement")->capture_default_str();
  app.add_option("--rollouts", rollouts, "K of the session")->capture_default_str();
  app.add_option("--horizon", horizon, "N of the session")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ThreadPool rollout_pool(threads), executor(threads + 1);
  service::BackendRegistry backends(rollout_pool, "auto");
  service::ServiceMetrics metrics("bench");
  service::ControlService service(service::ServiceOptions{}, backends, executor, metrics);
  std::unique_ptr<test::LoopbackServer> in_process_server;
  if (server.empty()) {
    in_process_server = std::make_unique<test::LoopbackServer>(&service);
    server = in_process_server->address();
  }

  v1::SessionConfig config;
  config.set_preset("thesis-sim");
  config.set_client_name("grpc_roundtrip_bench");
  config.mutable_settings()->set_rollouts(rollouts);
  config.mutable_settings()->set_horizon_steps(horizon);
  auto* w = config.add_waypoints_m();
  w->set_z(5.0);
  grpc::Status status;
  auto stream = client::ControlStream::open(client::connect(server), config, nullptr, &status);
  if (!stream) {
    std::fprintf(stderr, "grpc_roundtrip_bench: %s\n", status.error_message().c_str());
    return 1;
  }
  std::vector<double> rtt, solve, beyond;
  v1::DroneState s;
  s.mutable_position_m()->set_z(5.0);
  s.mutable_orientation()->set_w(1.0);
  s.mutable_velocity_m_s();
  s.mutable_body_rate_rad_s();
  for (int i = 0; i < steps + 200; ++i) {
    s.set_sequence(static_cast<std::uint64_t>(i));
    s.set_stamp_ns(static_cast<std::int64_t>(i) * 10000000);
    const auto t0 = std::chrono::steady_clock::now();
    stream->send(s);
    const auto cmd = stream->receive(std::chrono::seconds(5));
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!cmd) {
      std::fprintf(stderr, "grpc_roundtrip_bench: no command for state %d\n", i);
      return 1;
    }
    if (i < 200) continue;  // warm-up: connection, caches, thread wake-ups
    rtt.push_back(dt);
    solve.push_back(cmd->solve_duration_s());
    beyond.push_back(dt - cmd->solve_duration_s());
  }
  stream->close();
  std::printf("| K=%d N=%d, %d steps | p50 [us] | p90 [us] | p99 [us] |\n| --- | --- | --- | --- |\n", rollouts,
              horizon, steps);
  auto row = [](const char* name, const std::vector<double>& v) {
    std::printf("| %s | %.0f | %.0f | %.0f |\n", name, 1e6 * sim::percentile(v, 50), 1e6 * sim::percentile(v, 90),
                1e6 * sim::percentile(v, 99));
  };
  row("round trip", rtt);
  row("solve (server)", solve);
  row("beyond the solve", beyond);
  return 0;
}
