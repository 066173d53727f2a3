#include "sim_client/plant_flags.hpp"

#include <stdexcept>

namespace mppi::sim {

void addPlantFlags(CLI::App& app, PlantFlags& f) {
  const char* group = "Plant (what is flown; everything off by default)";
  app.add_option("--plant", f.plant,
                 "ideal: the controller's own model (thesis 5.2); realistic: motor lag, drag, "
                 "rate controller and mixer of an airframe file (thesis 5.3)")
      ->check(CLI::IsMember({"ideal", "realistic"}))
      ->capture_default_str()
      ->group(group);
  app.add_option("--airframe", f.airframe,
                 "airframe JSON for the realistic plant; the session's drone model is derived from it too "
                 "(default: data/airframes/<preset>.json against the preset's model)")
      ->check(CLI::ExistingFile)
      ->group(group);
  app.add_option("--plant-airframe", f.plant_airframe,
                 "airframe JSON for the realistic plant only: the session keeps the preset's model (model error)")
      ->check(CLI::ExistingFile)
      ->excludes("--airframe")
      ->group(group);
  app.add_option("--estimation-noise", f.estimation_noise,
                 "noise on the state the server sees, in multiples of the reference figures (3.5 mm, 3.5 cm/s, "
                 "3.5 mrad, 3.5 mrad/s per sample); 0: exact")
      ->check(CLI::Range(0.0f, 100.0f))
      ->capture_default_str()
      ->group(group);
  app.add_option("--latency-ms", f.latency_ms, "command latency: a command reaches the drone this long after its state")
      ->check(CLI::Range(0.0f, 1000.0f))
      ->capture_default_str()
      ->group(group);
  app.add_option("--latency-jitter-ms", f.latency_jitter_ms, "... plus a uniform jitter up to this")
      ->check(CLI::Range(0.0f, 1000.0f))
      ->capture_default_str()
      ->group(group);
  // Every value given is kept and counted in plantOptions(): taking the last values, the
  // executables' policy for flags given twice, let a single value through as if it were three.
  app.add_option("--wind", f.wind, "constant wind x y z [m/s] (realistic plant)")
      ->expected(3)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->group(group);
  app.add_option("--gusts", f.gusts, "gusts: std per axis [m/s] and correlation time [s] (realistic plant)")
      ->expected(2)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->group(group);
}

PlantOptions plantOptions(const PlantFlags& f, const std::string& preset, std::optional<core::DroneParameters>* model) {
  PlantOptions o;
  o.kind = plantKindFromName(f.plant);
  o.estimation_noise = f.estimation_noise;
  o.latency_s = f.latency_ms * 1e-3f;
  o.latency_jitter_s = f.latency_jitter_ms * 1e-3f;
  // Both flags collect every value given (see plantFlags); a flag given twice takes its last set.
  if (f.wind.empty() || f.wind.size() % 3 != 0)
    throw std::runtime_error("--wind takes three values: x y z [m/s]; got " + std::to_string(f.wind.size()));
  if (f.gusts.empty() || f.gusts.size() % 2 != 0)
    throw std::runtime_error("--gusts takes two values: std per axis [m/s], correlation time [s]; got " +
                             std::to_string(f.gusts.size()));
  const float* wind = f.wind.data() + f.wind.size() - 3;
  o.wind_m_s = {wind[0], wind[1], wind[2]};
  o.gust_std_m_s = f.gusts[f.gusts.size() - 2];
  o.gust_time_s = f.gusts.back();
  if (o.gust_std_m_s < 0.0f || !(o.gust_time_s > 0.0f))
    throw std::runtime_error("--gusts: the std must be >= 0 and the correlation time > 0");
  if (o.kind == PlantKind::kIdeal && (o.windy() || !f.airframe.empty() || !f.plant_airframe.empty()))
    throw std::runtime_error("--wind, --gusts, --airframe and --plant-airframe need --plant realistic");
  if (o.kind == PlantKind::kRealistic) {
    if (!f.airframe.empty()) {
      o.airframe = loadAirframe(f.airframe);
      *model = controllerModel(*o.airframe);
    } else {
      o.airframe = loadAirframe(f.plant_airframe.empty() ? defaultAirframePath(preset) : f.plant_airframe);
    }
  }
  return o;
}

}  // namespace mppi::sim
