#pragma once
// proto <-> core conversion and validation at the service boundary. Everything that comes off
// the wire is checked here; a failure is an INVALID_ARGUMENT status whose message names the
// field. Nothing below the service layer sees a proto type.
#include <grpcpp/support/status.h>

#include "core/drone_model.hpp"
#include "server/mppi/mppi_settings.hpp"
#include "server/mppi/waypoint_controller.hpp"
#include "mppi/v1/control.pb.h"

namespace mppi::service {

struct RequestLimits {
  int max_waypoints = 10000;
  int max_obstacles = 1024;
  double quaternion_norm_tolerance = 1e-3;
};

struct ParsedSession {
  core::DroneParameters drone;
  MppiSettings settings;
  ControlTask task;
  std::string backend;
};

/// Validates a SessionConfig and resolves it against the server defaults.
grpc::Status parseSessionConfig(const v1::SessionConfig& config, const MppiSettings& defaults,
                                const RequestLimits& limits, ParsedSession* out);

/// Validates a DroneState (finite numbers, unit quaternion) and converts it.
grpc::Status parseDroneState(const v1::DroneState& state, const RequestLimits& limits, core::State* out);

void toProto(const core::DroneParameters& p, v1::DroneModel* out);
void toProto(const MppiSettings& s, v1::ControllerSettings* out);
void toProto(const core::State& s, v1::DroneState* out);
core::State fromProto(const v1::DroneState& s);  ///< no validation (clients, tests)

}  // namespace mppi::service
