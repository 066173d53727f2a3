#pragma once
// Which plant a flight flies and what disturbs it: chosen by flags (mppi-sim, mppi-experiment:
// --plant, --airframe, --estimation-noise, --latency-ms, --latency-jitter-ms, --wind, --gusts),
// never by editing code. Everything is off by default: the ideal plant, exact state, no delay.
#include <memory>
#include <optional>
#include <string>

#include "core/state.hpp"
#include "sim_client/airframe.hpp"
#include "sim_client/plant.hpp"

namespace mppi::sim {

enum class PlantKind { kIdeal, kRealistic };

struct PlantOptions {
  PlantKind kind = PlantKind::kIdeal;
  /// The realistic plant's airframe; unset: data/airframes/<preset>.json.
  std::optional<Airframe> airframe;
  float estimation_noise = 0.0f;  ///< multiples of the reference noise figures (0: exact state)
  float latency_s = 0.0f;         ///< command latency, fixed part
  float latency_jitter_s = 0.0f;  ///< plus U(0, jitter)
  core::Vec3 wind_m_s;            ///< constant wind (realistic plant: it has drag)
  float gust_std_m_s = 0.0f;      ///< gusts per axis (Ornstein-Uhlenbeck)
  float gust_time_s = 2.0f;       ///< their correlation time
  bool motors_spun_up = true;     ///< rotors at hover speed at the start (false: at rest)

  /// Whether the air moves (wind or gusts).
  bool windy() const { return gust_std_m_s > 0.0f || wind_m_s.x != 0.0f || wind_m_s.y != 0.0f || wind_m_s.z != 0.0f; }
};

/// "ideal" or "realistic"; throws std::invalid_argument otherwise.
PlantKind plantKindFromName(const std::string& name);
const char* plantKindName(PlantKind kind);

/// The airframe a realistic flight of `preset` flies when none is given (data/airframes/PRESET.json,
/// found as core::shippedDataFile says); throws when the preset has none.
std::string defaultAirframePath(const std::string& preset);

/// The plant for one run: the ideal simulator of `model`, or the realistic plant of the airframe
/// with wind seeded by `seed`.
std::unique_ptr<Plant> makePlant(const PlantOptions& options, const core::DroneModel& model, const core::State& initial,
                                 std::uint64_t seed);

}  // namespace mppi::sim
