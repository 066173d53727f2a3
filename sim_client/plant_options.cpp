#include "sim_client/plant_options.hpp"

#include <stdexcept>

#include "core/data_files.hpp"
#include "core/drone_model.hpp"

#include "sim_client/disturbances.hpp"
#include "sim_client/ideal_simulator.hpp"
#include "sim_client/realistic_plant.hpp"

namespace mppi::sim {

PlantKind plantKindFromName(const std::string& name) {
  if (name == "ideal") return PlantKind::kIdeal;
  if (name == "realistic") return PlantKind::kRealistic;
  throw std::invalid_argument("plant \"" + name + "\" is not ideal or realistic");
}

const char* plantKindName(PlantKind kind) { return kind == PlantKind::kIdeal ? "ideal" : "realistic"; }

std::string defaultAirframePath(const std::string& preset) {
  if (!core::findDronePreset(preset))
    throw std::runtime_error("unknown drone preset '" + preset + "' (presets: " + core::dronePresetNames() + ")");
  return core::shippedDataFile("airframes/" + preset + ".json");
}

std::unique_ptr<Plant> makePlant(const PlantOptions& options, const core::DroneModel& model, const core::State& initial,
                                 std::uint64_t seed) {
  if (options.kind == PlantKind::kIdeal) return std::make_unique<IdealSimulator>(model, initial);
  if (!options.airframe) throw std::invalid_argument("the realistic plant needs an airframe");
  std::function<core::Vec3(double)> wind;
  if (options.windy()) {
    auto field = std::make_shared<WindField>(options.wind_m_s, options.gust_std_m_s, options.gust_time_s, seed);
    wind = [field](double t) { return field->at(t); };
  }
  return std::make_unique<RealisticPlant>(*options.airframe, initial, options.motors_spun_up, std::move(wind));
}

}  // namespace mppi::sim
