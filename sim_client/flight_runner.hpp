#pragma once
// Flies one track against the server in lockstep: send the state, receive the command that
// answers it, integrate one control period, repeat. Stale or missing commands -> failsafe hover.
#include <chrono>
#include <memory>
#include <string>

#include "client/control_client.hpp"
#include "sim_client/flight_stats.hpp"
#include "core/track.hpp"

namespace mppi::sim {

struct FlightOptions {
  std::string preset = "thesis-sim";
  std::string backend;                     ///< "" lets the server choose
  core::MppiSettings settings;             ///< values of the settings named in `overrides`
  std::vector<std::string> overrides;      ///< settings sent to the server; the seed is set per run
  std::vector<core::Cylinder> obstacles;
  double max_time_s = 0.0;                 ///< 0: 2x the path at reference speed + 10 s
  std::chrono::microseconds command_timeout{200000};  ///< wall-clock wait for a command
  bool realtime = false;                   ///< pace the loop at the control period
  std::string csv_path;                    ///< per-step log (state sent, command received), empty for none
  std::string client_name = "mppi-sim";
};

/// The tilt past which a flight counts as crashed: body z more than this from world z.
constexpr float kCrashTiltRad = 1.7453293f;  // 100 degrees: past level-inverted, no recovery in a waypoint flight

/// Why a state is a crash for a track's bounds ("" when it is not): at or below the ground,
/// tilted past kCrashTiltRad, outside the box, or non-finite.
std::string crashOf(const core::State& x, const core::TrackBounds& bounds);

/// Returns false with `error` set when the session could not run (server down, rejected config).
bool flyTrack(const std::shared_ptr<grpc::Channel>& channel, const core::Track& track, const FlightOptions& options,
              std::uint64_t seed, FlightResult* result, std::string* error);

}  // namespace mppi::sim
