#pragma once
// A session flown by hand in lockstep with the ideal simulator (send the state, wait for its
// command, step 10 ms), for tests that change the session mid-flight (SessionUpdate).
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "client/control_client.hpp"
#include "proto/wire/wire.hpp"
#include "sim_client/ideal_simulator.hpp"

namespace mppi::test {

/// A session flown by hand in lockstep with the ideal simulator, for updates mid-flight.
class HandFlight {
 public:
  HandFlight(const std::shared_ptr<grpc::Channel>& channel, std::vector<core::Vec3> waypoints, core::Vec3 start,
             const std::string& backend = "")
      : model_(core::makeDroneModel(*core::findDronePreset("thesis-sim"))) {
    client::SessionRequest r;
    r.waypoints = std::move(waypoints);
    r.settings.rollouts = 256;
    r.overrides = {"rollouts"};
    r.backend = backend;
    grpc::Status status;
    stream_ = client::ControlStream::open(channel, client::sessionConfig(r), &accepted_, &status);
    if (!stream_) throw std::runtime_error(status.error_message());
    core::State x0;
    x0.position = start;
    sim_ = std::make_unique<sim::IdealSimulator>(model_, x0);
  }
  /// Flies up to `steps` control periods or until the track is complete; the last command.
  v1::Command fly(int steps) {
    v1::Command last;
    for (int i = 0; i < steps; ++i, ++sequence_) {
      if (!stream_->send(sim_->state(), sequence_, static_cast<std::int64_t>(sequence_) * 10000000)) break;
      const auto cmd = stream_->receive(std::chrono::seconds(30));
      if (!cmd) break;
      last = *cmd;
      if (last.status() == v1::COMMAND_STATUS_TRACK_COMPLETE) break;
      sim_->step(wire::commandControl(last), 0.01f);
    }
    return last;
  }
  client::ControlStream& stream() { return *stream_; }
  const sim::IdealSimulator& sim() const { return *sim_; }

 private:
  core::DroneModel model_;
  v1::SessionAccepted accepted_;
  std::unique_ptr<client::ControlStream> stream_;
  std::unique_ptr<sim::IdealSimulator> sim_;
  std::uint64_t sequence_ = 0;
};

/// A SessionUpdate changing only the waypoints.
inline v1::SessionUpdate waypointUpdate(v1::SessionUpdate::WaypointChange change,
                                        const std::vector<core::Vec3>& waypoints) {
  v1::SessionUpdate u;
  u.set_waypoint_change(change);
  for (const auto& w : waypoints) wire::toProto(w, u.add_waypoints_m());
  return u;
}

}  // namespace mppi::test
