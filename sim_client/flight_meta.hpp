#pragma once
// What a flight's CSV log does not say and its plots need (mppi-plot): the track flown, the
// drone's input limits as the server resolved them, and the session's settings that shape the
// flight. Written beside the CSV as <log>.meta.json; mppi-replay ignores it.
#include <string>

#include "core/drone_model.hpp"
#include "core/track.hpp"

namespace mppi::sim {

struct FlightMeta {
  core::Track track;
  core::DroneParameters drone;
  double waypoint_radius_m = 0.0;
  double control_period_s = 0.0;
  double reference_speed_m_s = 0.0;
  std::string reference;  ///< "linear" or "primitive", as asked for
};

/// "flight.csv" -> "flight.meta.json" (a path without .csv gets .meta.json appended).
std::string metaPathFor(const std::string& csv_path);
/// Throws std::runtime_error when the file cannot be written.
void writeFlightMeta(const FlightMeta& meta, const std::string& path);

}  // namespace mppi::sim
