#pragma once
// Flies one track against the server in lockstep: send the state, receive the command that
// answers it, integrate one control period, repeat. Stale or missing commands -> failsafe hover.
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "client/control_client.hpp"
#include "core/track.hpp"
#include "sim_client/flight_stats.hpp"
#include "sim_client/plant_options.hpp"

namespace mppi::sim {

struct FlightOptions {
  std::string preset = "thesis-sim";
  std::optional<core::DroneParameters> model;  ///< the session's drone by its parameters (else the preset)
  PlantOptions plant;                          ///< what is flown: ideal (default) or realistic, disturbances
  std::string backend;                 ///< "" lets the server choose
  core::MppiSettings settings;         ///< values of the settings named in `overrides`
  std::vector<std::string> overrides;  ///< settings sent to the server; the seed is set per run
  double max_time_s = 0.0;             ///< 0: 2x the path at reference speed + 10 s
  /// Realtime: the loop runs at the control period, and a command that takes longer than this
  /// (or arrives after its valid_for_s) is stale: the failsafe flies. Not realtime (lockstep):
  /// simulated time stands still while the server answers, so no command is stale for being
  /// late; the wait is bounded by lockstep_timeout only, so that a dead server ends the flight.
  /// Tests fly in lockstep and so never depend on the machine's speed.
  std::chrono::microseconds command_timeout{200000};
  std::chrono::microseconds lockstep_timeout{30000000};
  bool realtime = false;     ///< pace the loop at the control period
  /// A session whose server goes away is reopened on another behind the same name within this
  /// (client::FailoverSession), else the flight ends.
  std::chrono::milliseconds resume_within{1000};
  std::string csv_path;      ///< per-step log (state sent, command received), empty for none
  bool record_path = false;  ///< keep every step's position in FlightResult::path
  std::string client_name = "mppi-sim";
  /// A flight tilted past max_tilt_deg for longer than max_tilt_s has crashed (TumbleWatch).
  float max_tilt_deg = 120.0f;
  float max_tilt_s = 1.5f;
};

/// Why a state is a crash for a track's bounds ("" when it is not): at or below the ground,
/// outside the box, or non-finite.
std::string crashOf(const core::State& x, const core::TrackBounds& bounds);

/// Tumbling: tilted more than max_tilt_deg (body z from world z) for longer than max_s without
/// a break. A tilt limit alone would fail good flights: the thesis drone (T/mg = 3.3) dives
/// faster than g by rolling past inverted, up to 177 deg and 0.49 s beyond 120 deg in flights
/// that pass every waypoint (dev VM, 3 generated tracks, linear reference).
class TumbleWatch {
 public:
  TumbleWatch(float max_tilt_deg, float max_s)
      : cos_limit_(std::cos(max_tilt_deg * 3.14159265f / 180.0f)), max_s_(max_s) {}
  /// True once the drone has been tilted past the limit for longer than max_s.
  bool update(const core::State& x, float dt) {
    beyond_s_ = core::bodyZAxis(x.orientation).z < cos_limit_ ? beyond_s_ + dt : 0.0f;
    return beyond_s_ > max_s_;
  }

 private:
  float cos_limit_, max_s_;
  float beyond_s_ = 0.0f;
};

/// Whether `p` is inside any of the obstacles (exact shapes, no clearance).
bool insideObstacle(const std::vector<core::Obstacle>& obstacles, core::Vec3 p);

/// Returns false with `error` set when the session could not run (server down, rejected config).
bool flyTrack(const std::shared_ptr<grpc::Channel>& channel, const core::Track& track, const FlightOptions& options,
              std::uint64_t seed, FlightResult* result, std::string* error);

}  // namespace mppi::sim
