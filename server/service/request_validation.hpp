#pragma once
// Validation at the service boundary. Everything that comes off the wire is checked here and
// converted by proto/wire; a failure is an INVALID_ARGUMENT status whose message names the
// field. Nothing below the service layer sees a proto type.
#include <grpcpp/support/status.h>

#include <optional>
#include <string>
#include <vector>

#include "core/drone_model.hpp"
#include "core/mppi_settings.hpp"
#include "core/state_bounds.hpp"
#include "mppi/v1/control.pb.h"
#include "mppi/v1/primitives.pb.h"
#include "server/mppi/waypoint_controller.hpp"

namespace mppi::service {

/// Bounds on what a client may send; the state's are core/state_bounds.hpp's, which the primitive
/// database checks its rows against too.
struct RequestLimits {
  int max_waypoints = 10000;
  int max_obstacles = 1024;
  double quaternion_norm_tolerance = 1e-3;
  double max_abs_position_m = core::kMaxAbsPositionM;   ///< every coordinate of states, waypoints, obstacles
  double max_speed_m_s = core::kMaxSpeedMS;             ///< |v|
  double max_body_rate_rad_s = core::kMaxBodyRateRadS;  ///< |omega|
  double max_obstacle_radius_m = 1e3;
};

struct ParsedSession {
  core::DroneParameters drone;
  core::MppiSettings settings;
  ControlTask task;
  std::string backend;
};

/// Every coordinate finite and within +-bound (the check of waypoints, positions, primitive queries).
bool finiteWithin(const v1::Vector3& v, double bound);

/// The obstacles of a PrepareMission request, checked (as a SessionConfig's) and converted.
grpc::Status parseMissionObstacles(const v1::PrepareMissionRequest& request, const RequestLimits& limits,
                                   std::vector<core::Obstacle>* out);

/// Validates a SessionConfig and resolves it against the server defaults.
grpc::Status parseSessionConfig(const v1::SessionConfig& config, const core::MppiSettings& defaults,
                                const RequestLimits& limits, ParsedSession* out);

/// A SessionUpdate resolved against the running task: what changes (nothing when unset).
struct ParsedUpdate {
  std::optional<std::vector<core::Vec3>> remaining_waypoints;  ///< the waypoints still to fly
  std::optional<std::vector<core::Obstacle>> obstacles;
  std::optional<float> reference_speed_m_s;
};

/// Validates a SessionUpdate for a session flying `current` with `passed` waypoints behind it.
grpc::Status parseSessionUpdate(const v1::SessionUpdate& update, const ControlTask& current, int passed,
                                const core::MppiSettings& settings, const RequestLimits& limits, ParsedUpdate* out);

/// Whether `m`'s dynamics stay finite, from hover, under each extreme command its limits allow,
/// over 50 steps of `step_s` (parseSessionConfig refuses a model whose do not).
bool dynamicsStayFinite(const core::DroneModel& m, float step_s);

/// How far the body may turn in one prediction step for the rollouts' RK4 to stay finite [rad].
constexpr float kMaxTurnPerStepRad = 2.5f;
/// INVALID_ARGUMENT for a measured state whose body rate turns the body more than
/// kMaxTurnPerStepRad in one prediction step of `step_s`.
grpc::Status checkStateIntegrable(const core::State& x, float step_s);

/// Validates a DroneState (required fields, finite and bounded numbers, unit quaternion) and
/// converts it.
grpc::Status parseDroneState(const v1::DroneState& state, const RequestLimits& limits, core::State* out);

}  // namespace mppi::service
