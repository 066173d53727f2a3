#include "sim_client/fleet_drone.hpp"

#include <algorithm>
#include <random>
#include <thread>

#include "client/control_client.hpp"
#include "core/drone_model.hpp"
#include "proto/wire/wire.hpp"
#include "sim_client/ideal_simulator.hpp"

namespace mppi::sim {

using Clock = std::chrono::steady_clock;

long stepsOver(const std::vector<double>& latency_s, double limit_s) {
  return std::count_if(latency_s.begin(), latency_s.end(), [limit_s](double s) { return s > limit_s; });
}

core::State fleetStartState(int index) {
  core::State x0;
  const int column = index % 32, row = index / 32;
  x0.position = {2.0f * static_cast<float>(column), 2.0f * static_cast<float>(row), 5.0f};
  return x0;
}

v1::SessionConfig fleetSessionConfig(const FleetDroneOptions& o) {
  v1::SessionConfig config;
  config.set_preset("thesis-sim");
  config.set_client_name("fleet-" + std::to_string(o.index));
  config.set_backend(o.backend);
  config.mutable_settings()->set_rollouts(o.rollouts);
  config.mutable_settings()->set_horizon_steps(o.horizon);
  config.mutable_settings()->set_seed(static_cast<std::uint64_t>(o.index) + 1);
  wire::toProto(fleetStartState(o.index).position, config.add_waypoints_m());  // hover where it starts
  return config;
}

FleetDroneResult flyFleetDrone(const std::shared_ptr<grpc::Channel>& channel, const FleetDroneOptions& o) {
  FleetDroneResult result;
  const v1::SessionConfig config = fleetSessionConfig(o);
  v1::SessionAccepted accepted;
  grpc::Status status;
  auto stream = client::ControlStream::open(channel, config, &accepted, &status, std::chrono::milliseconds(30000));
  if (!stream) {
    result.failed = true;
    result.error = status.error_message();
    return result;
  }
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  IdealSimulator drone(model, fleetStartState(o.index));
  std::mt19937 rng(static_cast<unsigned>(o.index));
  const auto period = std::chrono::microseconds(10000);
  auto next = o.start + std::chrono::microseconds(std::uniform_int_distribution<int>(0, 9999)(rng));
  const long steps = static_cast<long>(o.seconds * 100.0);
  const auto end = o.start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
  // Reserved up front, never grown in flight: the soak measures the process's RSS, and a
  // recorder that grows by 8 bytes a step (30 MB for 64 drones in 10 minutes) would read as a leak.
  result.latency_s.reserve(o.paced ? static_cast<size_t>(steps) : 0);
  if (!o.paced) std::this_thread::sleep_until(o.start);
  for (long i = 0; o.paced ? i < steps : Clock::now() < end; ++i) {
    if (o.paced) {
      std::this_thread::sleep_until(next);
      next += period;
    }
    v1::DroneState s;
    wire::toProto(drone.state(), &s);
    s.set_sequence(static_cast<std::uint64_t>(i));
    s.set_stamp_ns(i * 10000000);
    const auto t0 = Clock::now();
    if (!stream->send(s)) {  // the stream broke
      result.failed = true;
      result.error = stream->close().error_message();
      break;
    }
    const auto cmd = stream->receive(std::chrono::seconds(o.paced ? 2 : 120));
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (!cmd) {
      result.failed = true;
      const grpc::Status closed = stream->close();
      result.error = closed.ok() ? "no command within the wait" : closed.error_message();
      break;
    }
    drone.step(wire::commandControl(*cmd), 0.01f);
    if (i >= (o.paced ? 50 : 1)) result.latency_s.push_back(dt);  // the first half second warms up
    if (Clock::now() > next) next = Clock::now();                 // fell behind: do not burst to catch up
  }
  stream->close();
  return result;
}

}  // namespace mppi::sim
