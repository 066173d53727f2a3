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

void applyMrsX500Defaults(MppiSettings* s) {
  applyThesisTable57(s);
  // Beyond Table 5.7 (docs/realistic-plant.md, x500 sweep, 20 runs each on the realistic plant):
  // a 3 m leash lets the slow-turning x500 carry its speed through the corners (linear 2.05x ->
  // 1.87x the time-optimal lap; 2 m gains nothing, 5 m overshoots), and its primitives' stored
  // inputs, bang-bang at the rate limits, make a poor nominal tail for it (2.59x -> 2.05x at
  // 1.5 m without them, 1.84x with the 3 m leash).
  s->reference_max_lead_m = 3.0f;
  s->input_init = InputInit::kRepeatLast;
  // A 1.0 s horizon (10 steps of 0.1 s) and lambda 10 (2026-12-18 sweep, 10 runs per evaluation
  // track on the realistic plant): primitive 10.44 -> 9.33 s a lap, linear 10.63 -> 9.72 s, and
  // Table 5.8's d_ref at n_steps 80 0.70 m on average (1.00 m). Table 5.7's 1.5 s horizon makes
  // the rollouts commit to manoeuvres 1.5 s ahead that the noisy 3 rad/s x500 never flies, and
  // its lambda 1e-3 takes the single best noisy sample; N 8, 9, 11 and 15, and lambda 1e-3 to 100
  // were slower (docs/realistic-plant.md).
  s->horizon_steps = 10;
  s->lambda = 10.0f;
  // Eq. 4.4 as the thesis has it along the x500's primitives: the lag/contour split that makes the
  // agile drone's laps 2.1 % faster makes the x500's slower (0.35 / 0.1: 38.08 s over the four
  // evaluation tracks against 37.04 s, 3 runs each, realistic plant; docs/realistic-plant.md).
  s->costs.primitive.lag_share_ahead = 1.0f;
  s->costs.primitive.lag_share_behind = 1.0f;
  // On a prepared mission, its own whole-course time-optimal flight, flown 1.1 times slower than
  // solved (server/mppi/course_flight_reference.hpp): the primitive laps 1.67x -> 1.39x the
  // time-optimal lap, 100 runs per evaluation track; 1.05 misses more waypoints, 1.15 is slower
  // (10 runs each; docs/realistic-plant.md, 2026-12-22 fourth session).
  s->course_flight_time_scale = 1.1f;
}

void applyX500CloseTracking(MppiSettings* s) {
  applyMrsX500Defaults(s);
  // Table 5.8's reference held close (docs/realistic-plant.md, 2026-12-24): at n_steps 80 the
  // reference runs off at 4 m/s from a standing start, and the preset's lambda 10 averages the
  // rollouts into a command too timid to catch it (d_ref max 1.13-1.19 m on eval-2, where the
  // best flight scripts/reference_tracking_bound.py finds keeps 0.79 m). lambda 1 weights the
  // better rollouts, a 0.8 s horizon and twice the preset's noise reach the hard tilt and thrust
  // sooner (lambda 2, N 9 or Sigma x2.5 each let a run out past 1 m), and 2048 rollouts add margin
  // to the noisier search: 0.90-0.97 m over 10 runs, against 0.95-0.99 m with K 512.
  s->lambda = 1.0f;
  s->horizon_steps = 8;
  s->noise_variance = 2.0f * s->noise_variance;
  s->rollouts = 2048;
  // The thesis's reference is purely time-indexed: no leash (it still waits at a waypoint not
  // yet passed, so none is lost).
  s->reference_max_lead_m = 100.0f;
}

bool applyPresetSettings(const std::string& preset, MppiSettings* settings) {
  if (preset == "mrs-x500") {
    applyMrsX500Defaults(settings);
    return true;
  }
  return false;
}

const std::vector<NamedSettings>& namedSettingsPresets() {
  static const std::vector<NamedSettings> presets = {
      {"thesis-table52", "thesis Table 5.2 (the simulated drone, 5.2) with the linear reference of 5.3",
       [] { return thesisTable52Settings(); }},
      {"thesis-table57", "thesis Table 5.7 (the MRS x500, 5.3)",
       [] {
         MppiSettings s;
         applyThesisTable57(&s);
         return s;
       }},
      {"x500-close-tracking",
       "the mrs-x500 preset holding a timed linear reference close (Table 5.8): lambda 1, N 8, Sigma x2, K 2048, no "
       "leash",
       [] {
         MppiSettings s;
         applyX500CloseTracking(&s);
         return s;
       }},
  };
  return presets;
}

const NamedSettings* findNamedSettings(std::string_view name) {
  for (const auto& p : namedSettingsPresets())
    if (name == p.name) return &p;
  return nullptr;
}

float defaultCourseTolerance(const std::string& model) {
  MppiSettings s;
  applyPresetSettings(model, &s);
  return courseTolerance(s.costs.waypoint.radius_m);
}

}  // namespace mppi::core
