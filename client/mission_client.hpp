#pragma once
// PrepareMission for a track (mppi.v1.PrimitiveService): the server solves and stores the
// course's own primitives before take-off, so that the primitive reference flies exact fits.
#include <grpcpp/grpcpp.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/track.hpp"
#include "mppi/v1/primitives.grpc.pb.h"

namespace mppi::client {

/// What came back, counted.
struct MissionSummary {
  int stored = 0;         ///< solved now
  int already_there = 0;  ///< from an earlier call for the same course
  int failed = 0;
  double wall_s = 0.0;                ///< the server's solve and load time
  bool course_flight_asked = false;   ///< the server answered about the whole course's flight
  bool course_flight_stored = false;  ///< ... and holds it (db/course_flight.hpp)
  double course_flight_time_s = 0.0;
  std::string course_flight_reason;  ///< why not, when not
};

/// Asks the server behind `channel` to prepare `track` for drone model `model` (the track's name
/// marks the primitives, so that the same course asked again is answered from the database).
/// Solving takes about a second per triplet on one core: `timeout` bounds the wait.
grpc::Status prepareMission(grpc::Channel& channel, const core::Track& track, const std::string& model,
                            MissionSummary* summary, std::chrono::seconds timeout = std::chrono::seconds(600));

/// prepareMission for each track in turn (with its obstacles, which the solver keeps out of), a line each on `log`
/// ("prepared eval-1 for thesis-sim: 9 stored, 0 already there, 0 failed, 8.4 s"); false at the first that fails, its
/// status on `log`.
bool prepareMissions(grpc::Channel& channel, const std::vector<core::Track>& tracks, const std::string& model,
                     std::ostream& log);

/// The `--prepare-mission` flag of mppi-sim and mppi-experiment: sets `prepare` to call
/// prepareMissions before the flights.
CLI::Option* addPrepareMissionFlag(CLI::App& app, bool& prepare);

}  // namespace mppi::client
