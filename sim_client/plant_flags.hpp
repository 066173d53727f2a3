#pragma once
// The plant flags shared by mppi-sim and mppi-experiment, so that both fly the same plants under
// the same names (docs/realistic-plant.md).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sim_client/plant_options.hpp"

namespace mppi::sim {

struct PlantFlags {
  std::string plant = "ideal";
  std::string airframe;        ///< a user's airframe file: the plant and the session's model
  std::string plant_airframe;  ///< an airframe for the plant only (model-error studies)
  float estimation_noise = 0.0f;
  float latency_ms = 0.0f, latency_jitter_ms = 0.0f;
  std::vector<float> wind = {0.0f, 0.0f, 0.0f};
  std::vector<float> gusts = {0.0f, 2.0f};
};

void addPlantFlags(CLI::App& app, PlantFlags& flags);

/// The plant the flags ask for. With --airframe the session's model is the file's too (`model`
/// set); without it a realistic flight flies data/airframes/<preset>.json against the preset's
/// model, so the controller's model and the plant differ as they would on a real drone. Throws
/// std::runtime_error with the reason when the airframe cannot be read.
PlantOptions plantOptions(const PlantFlags& flags, const std::string& preset,
                          std::optional<core::DroneParameters>* model);

}  // namespace mppi::sim
