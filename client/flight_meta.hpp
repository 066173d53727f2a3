#pragma once
// What a flight's CSV log does not say and its readers need: the track flown, the drone's input
// limits as the server resolved them, the session's settings that shape the flight (mppi-plot),
// and the preset and noise seed it flew with (mppi-replay, which replays a log from them alone).
// mppi-sim writes it beside the CSV as <log>.meta.json.
#include <cstdint>
#include <optional>
#include <string>

#include "core/drone_model.hpp"
#include "core/track.hpp"
#include "mppi/v1/control.pb.h"

namespace mppi::client {

struct FlightMeta {
  core::Track track;
  core::DroneParameters drone;
  std::string preset;      ///< the session's drone preset ("" for a model sent whole)
  std::uint64_t seed = 0;  ///< the session's noise seed (mppi-sim's run number)
  /// Every setting as the server resolved it for the session (SessionAccepted.settings); the
  /// file's "settings" (radius, period, pace, reference) for mppi-plot are taken from it.
  v1::ControllerSettings session_settings;
};

/// "flight.csv" -> "flight.meta.json" (a path without .csv gets .meta.json appended).
std::string metaPathFor(const std::string& csv_path);
/// Throws std::runtime_error when the file cannot be written.
void writeFlightMeta(const FlightMeta& meta, const std::string& path);

/// What a replay needs of a meta file: the track, the preset, the seed and the settings.
struct RecordedFlight {
  core::Track track;
  std::string preset;
  std::uint64_t seed = 0;
  std::optional<v1::ControllerSettings> session_settings;  ///< absent in an older mppi-sim's file
};
/// Throws std::runtime_error naming the file when it cannot be read or lacks one of them (a meta
/// file of an older mppi-sim has no preset or seed).
RecordedFlight readRecordedFlight(const std::string& meta_path);

}  // namespace mppi::client
