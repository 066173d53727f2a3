#pragma once
// One drone of a load test (fleet_bench in process, mppi-fleet from other processes): its own
// control stream, an ideal simulator hovering to a point above its start, stepping at 100 Hz
// from a random phase (paced) or back to back (an abusive client), recording every step's
// round trip (state sent -> command received) after a warm-up.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "core/state.hpp"
#include "mppi/v1/control.pb.h"

namespace mppi::sim {

struct FleetDroneOptions {
  int index = 0;  ///< the drone's place on a 2 m grid, 32 to a row, and its noise seed
  int rollouts = 512, horizon = 20;
  std::string backend;  ///< "" lets the server choose
  double seconds = 3.0;
  bool paced = true;  ///< 100 Hz from a random phase; false: back to back until `seconds` pass
  std::chrono::steady_clock::time_point start;  ///< when every drone of the fleet begins
};

struct FleetDroneResult {
  std::vector<double> latency_s;  ///< per recorded step
  bool failed = false;            ///< the session did not open, or a command never came
  std::string error;              ///< why, as the server said it ("" when it did not)
};

/// The drone's session: thesis-sim, K and N of the options, one waypoint 5 m up its grid point.
v1::SessionConfig fleetSessionConfig(const FleetDroneOptions& options);
/// Hovering at its grid point (2 m apart, 32 to a row, 5 m up).
core::State fleetStartState(int index);

FleetDroneResult flyFleetDrone(const std::shared_ptr<grpc::Channel>& channel, const FleetDroneOptions& options);

/// Steps above `limit_s`.
long stepsOver(const std::vector<double>& latency_s, double limit_s);

}  // namespace mppi::sim
