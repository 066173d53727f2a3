#include "core/preset_settings.hpp"

namespace mppi::core {

void applyThesisTable57(MppiSettings* s) {
  s->rollouts = 512;
  s->horizon_steps = 15;
  s->step_s = 0.1f;
  s->control_period_s = 0.01f;
  s->lambda = 1e-3f;
  s->noise_variance = {1.7f, {0.4f, 0.4f, 0.2f}};
  s->costs.input.r = {0.01f, {0.05f, 0.05f, 0.1f}};
  s->costs.input.r_delta = {0.05f, {0.1f, 0.1f, 0.3f}};
  // "c_p^ref to penalize the 3D position distance": the linear reference by position alone.
  s->costs.tracking = {100.0f, 0.0f, 0.0f, 0.0f};
  s->costs.waypoint.reward = 10000.0f;
  s->costs.waypoint.radius_m = 1.0f;
  s->costs.waypoint.distance_weight = 100.0f;
  // The thesis flew the x500 without the database (its primitives were computed for the other drone).
  s->reference = ReferenceKind::kLinear;
  s->reference_max_lead_m = 1.5f;
}

bool applyPresetSettings(const std::string& preset, MppiSettings* settings) {
  if (preset == "mrs-x500") {
    applyThesisTable57(settings);
    return true;
  }
  return false;
}

}  // namespace mppi::core
