#include "core/mppi_settings.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mppi::core {
namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string rangeText(const SettingSpec& spec) {
  if (spec.kind == SettingKind::kSeed) return "any";
  if (spec.kind == SettingKind::kChoice) {
    std::string names;
    for (const char* c : spec.choices) names += std::string(names.empty() ? "" : ", ") + c;
    return names;
  }
  return std::string(spec.min_exclusive ? "(" : "[") + fmt(spec.min) + ", " + fmt(spec.max) + "]";
}

bool inRange(const SettingSpec& spec, double v) {
  // The settings are floats: compare with the bounds as floats, so that 0.1f is within [.., 0.1].
  const auto hi = static_cast<double>(static_cast<float>(spec.max));
  const auto lo = static_cast<double>(static_cast<float>(spec.min));
  if (!std::isfinite(v) || v > hi) return false;
  return spec.min_exclusive ? v > lo : v >= lo;
}

// Row builders: one line per setting, its accessor beside its name.
using Int = int* (*)(MppiSettings&);
using Real = float* (*)(MppiSettings&);
using Diag = Control* (*)(MppiSettings&);
SettingSpec integer(const char* n, const char* sym, const char* doc, double lo, double hi, Int get) {
  SettingSpec s{n, sym, "", doc, SettingKind::kInteger, lo, hi, false};
  s.integer = get;
  return s;
}
/// `open_min`: the range is (lo, hi] instead of [lo, hi].
SettingSpec real(const char* n, const char* sym, const char* unit, const char* doc, double lo, double hi, bool open_min,
                 Real get) {
  SettingSpec s{n, sym, unit, doc, SettingKind::kReal, lo, hi, open_min};
  s.real = get;
  return s;
}
SettingSpec choice(const char* n, const char* doc, std::vector<const char*> names, int (*get)(const MppiSettings&),
                   void (*set)(MppiSettings&, int)) {
  SettingSpec s{n, "", "", doc, SettingKind::kChoice, 0, static_cast<double>(names.size()) - 1, false};
  s.choices = std::move(names);
  s.get_choice = get;
  s.set_choice = set;
  return s;
}
SettingSpec diagonal(const char* n, const char* sym, const char* doc, double lo, double hi, Diag get) {
  SettingSpec s{n, sym, "", doc, SettingKind::kDiagonal, lo, hi, false};
  s.diagonal = get;
  return s;
}

// The rows. Weights stop at 1e7 and positions at 1e4 m (the state bound), so that c * |dx|^2
// summed over 200 steps stays below 1e20, far from float's 3e38.
std::vector<SettingSpec> makeSpecs() {
  constexpr double kW = 1e7;  // largest cost weight
  constexpr bool kOpen = true, kClosed = false;
  // Radii, paces and leads above 0 but as small as 1e-40 were accepted: a reference that never
  // moves, a neighbourhood no state enters. A centimetre (per second) is the least that flies.
  constexpr double kMinLengthM = 0.01;
  using M = MppiSettings;
  SettingSpec seed{"seed", "", "", "noise seed", SettingKind::kSeed, 0, 0, false};
  seed.seed = [](M& m) { return &m.seed; };
  return {
      integer("rollouts", "K", "rollouts per iteration", 1, 65536, [](M& m) { return &m.rollouts; }),
      integer("horizon_steps", "N", "prediction steps", 1, 200, [](M& m) { return &m.horizon_steps; }),
      integer("input_smoothing_half_width", "",
              "half width m of the Savitzky-Golay smoothing of the nominal after each update (0: off)", 0, 10,
              [](M& m) { return &m.input_smoothing_half_width; }),
      real("step_s", "Δt", "s", "prediction step", 1e-3, 0.1, kClosed, [](M& m) { return &m.step_s; }),
      real("control_period_s", "", "s", "time between iterations; the nominal shifts by this much (at most N Δt)", 1e-3,
           1.0, kClosed, [](M& m) { return &m.control_period_s; }),
      real("lambda", "λ", "", "softmax temperature (Eq. 2.7)", 0, 1e3, kOpen, [](M& m) { return &m.lambda; }),
      diagonal("noise_variance", "Σ", "noise covariance of (F_t, ω_x, ω_y, ω_z)", 0, 1e3,
               [](M& m) { return &m.noise_variance; }),
      diagonal("input_weight", "R", "input weight (Eq. 4.2; thrust as offset from hover)", 0, 1e3,
               [](M& m) { return &m.costs.input.r; }),
      diagonal("input_change_weight", "R_Δ", "input-change weight (Eq. 4.2)", 0, 1e3,
               [](M& m) { return &m.costs.input.r_delta; }),
      real("tracking_position_weight", "c_p^ref", "", "reference position weight (Eq. 4.4)", 0, kW, kClosed,
           [](M& m) { return &m.costs.tracking.position; }),
      real("tracking_orientation_weight", "c_q^ref", "", "reference attitude weight (Eq. 4.4, 4.7)", 0, kW, kClosed,
           [](M& m) { return &m.costs.tracking.orientation; }),
      real("tracking_velocity_weight", "c_v^ref", "", "reference velocity weight (Eq. 4.4)", 0, kW, kClosed,
           [](M& m) { return &m.costs.tracking.velocity; }),
      real("tracking_body_rate_weight", "c_ω^ref", "", "reference body-rate weight (Eq. 4.4)", 0, kW, kClosed,
           [](M& m) { return &m.costs.tracking.body_rate; }),
      real("waypoint_reward", "c_w", "", "reward for entering a waypoint neighbourhood (Eq. 4.8)", 0, kW, kClosed,
           [](M& m) { return &m.costs.waypoint.reward; }),
      real("waypoint_radius_m", "d_w", "m", "waypoint neighbourhood radius", kMinLengthM, 100, kClosed,
           [](M& m) { return &m.costs.waypoint.radius_m; }),
      real("waypoint_distance_weight", "c_p^w", "1/m",
           "cost per metre of a rollout's closest approach to the next waypoint (thesis 5.3, Table 5.7)", 0, kW,
           kClosed, [](M& m) { return &m.costs.waypoint.distance_weight; }),
      real("collision_cost", "c_obs", "", "cost per state in an obstacle (Eq. 5.1)", 0, kW, kClosed,
           [](M& m) { return &m.costs.obstacle.collision_cost; }),
      real("obstacle_clearance_m", "", "m",
           "added to every obstacle radius and half size (the drone's size and a margin)", 0, 100, kClosed,
           [](M& m) { return &m.costs.obstacle.clearance_m; }),
      real("reference_speed_m_s", "", "m/s", "speed of the linear waypoint reference", kMinLengthM, 50, kClosed,
           [](M& m) { return &m.reference_speed_m_s; }),
      real("reference_max_lead_m", "", "m", "how far the reference may lead the drone", kMinLengthM, 100, kClosed,
           [](M& m) { return &m.reference_max_lead_m; }),
      real("reference_max_accel_m_s2", "", "m/s^2",
           "the linear reference's acceleration limit at the start, corners and end (0: one speed throughout)", 0, 100,
           kClosed, [](M& m) { return &m.reference_max_accel_m_s2; }),
      real("reference_pair_time_s", "", "s",
           "time the linear reference takes for each leg, thesis 5.3's n_steps x 0.01 s (0: reference_speed_m_s "
           "throughout)",
           0, 100, kClosed, [](M& m) { return &m.reference_pair_time_s; }),
      real("course_flight_time_scale", "", "",
           "fly a prepared mission's whole-course time-optimal flight this many times slower than solved (0: "
           "primitives only, else at least 1; reference primitive)",
           0, 10, kClosed, [](M& m) { return &m.course_flight_time_scale; }),
      seed,
      choice(
          "reference", "what the rollouts track: linear waypoint reference or motion primitives",
          {"linear", "primitive"}, [](const M& m) { return static_cast<int>(m.reference); },
          [](M& m, int v) { m.reference = static_cast<ReferenceKind>(v); }),
      choice(
          "input_init", "tail of the nominal after a shift (Alg. 2 line 17): primitive inputs or the last input",
          {"primitive", "repeat_last"}, [](const M& m) { return static_cast<int>(m.input_init); },
          [](M& m, int v) { m.input_init = static_cast<InputInit>(v); }),
      choice(
          "delay_compensation",
          "predict the state over the session's measured command latency before optimising (thesis 5.4)",
          {"off", "predict"}, [](const M& m) { return static_cast<int>(m.delay_compensation); },
          [](M& m, int v) { m.delay_compensation = static_cast<DelayCompensation>(v); }),
      real("primitive_position_weight", "c_p^π", "", "primitive position weight (Eq. 4.4, 4.9)", 0, kW, kClosed,
           [](M& m) { return &m.costs.primitive.position; }),
      real("primitive_orientation_weight", "c_q^π", "", "primitive attitude weight (Eq. 4.4, 4.9)", 0, kW, kClosed,
           [](M& m) { return &m.costs.primitive.orientation; }),
      real("primitive_velocity_weight", "c_v^π", "", "primitive velocity weight (Eq. 4.4, 4.9)", 0, kW, kClosed,
           [](M& m) { return &m.costs.primitive.velocity; }),
      real("primitive_body_rate_weight", "c_ω^π", "", "primitive body-rate weight (Eq. 4.4, 4.9)", 0, kW, kClosed,
           [](M& m) { return &m.costs.primitive.body_rate; }),
      real("primitive_lag_share_ahead", "", "",
           "share of c_p^π that a position error along the primitive, ahead of its sample, pays (1: Eq. 4.4)", 0, 1,
           kClosed, [](M& m) { return &m.costs.primitive.lag_share_ahead; }),
      real("primitive_lag_share_behind", "", "",
           "share of c_p^π that a position error along the primitive, behind its sample, pays (1: Eq. 4.4)", 0, 1,
           kClosed, [](M& m) { return &m.costs.primitive.lag_share_behind; }),
  };
}

float* entries(Control* c, int i) {
  float* e[4] = {&c->thrust, &c->body_rate.x, &c->body_rate.y, &c->body_rate.z};
  return e[i];
}

}  // namespace

MppiSettings thesisTable52Settings() {
  MppiSettings s;
  s.horizon_steps = 20;
  s.step_s = 0.01f;
  s.lambda = 1e-5f;
  s.reference_max_lead_m = 1.5f;
  s.costs.input.r = {0.01f, {0.2f, 0.2f, 0.2f}};
  s.costs.input.r_delta = {0.01f, {0.2f, 0.2f, 0.2f}};
  s.costs.tracking.velocity = 0.1f;
  s.costs.primitive = {800.0f, 5.0f, 5.0f, 5.0f};
  return s;
}

const std::vector<SettingSpec>& settingSpecs() {
  static const std::vector<SettingSpec> specs = makeSpecs();
  return specs;
}

const SettingSpec* findSetting(std::string_view name) {
  for (const SettingSpec& s : settingSpecs())
    if (name == s.name) return &s;
  return nullptr;
}

const SettingSpec& settingSpec(std::string_view name) {
  const SettingSpec* s = findSetting(name);
  if (s == nullptr) throw std::out_of_range("no setting named " + std::string(name));
  return *s;
}

std::string validateSettings(const MppiSettings& settings) {
  auto& s = const_cast<MppiSettings&>(settings);  // the accessors only read here
  for (const SettingSpec& spec : settingSpecs()) {
    bool ok = true;
    switch (spec.kind) {
      case SettingKind::kInteger:
        ok = inRange(spec, *spec.integer(s));
        break;
      case SettingKind::kReal:
        ok = inRange(spec, *spec.real(s));
        break;
      case SettingKind::kDiagonal:
        for (int i = 0; i < 4; ++i) ok = ok && inRange(spec, *entries(spec.diagonal(s), i));
        break;
      case SettingKind::kSeed:
        break;
      case SettingKind::kChoice:
        ok = inRange(spec, spec.get_choice(s));
        break;
    }
    if (!ok)
      return std::string("settings.") + spec.name + " must be in " + rangeText(spec) +
             (spec.kind == SettingKind::kDiagonal ? " (every entry)" : "");
  }
  // A course flight flown faster than solved is faster than time-optimal; tiny scales overflow.
  if (s.course_flight_time_scale > 0.0f && s.course_flight_time_scale < kMinCourseFlightTimeScale)
    return "settings.course_flight_time_scale must be 0 (off) or in [" + fmt(kMinCourseFlightTimeScale) + ", 10]";
  // The one rule across settings: a shift longer than the horizon would leave no plan.
  if (s.control_period_s > s.step_s * static_cast<float>(s.horizon_steps) * (1.0f + 1e-6f))
    return "settings.control_period_s must be at most horizon_steps * step_s (" +
           fmt(s.step_s * static_cast<float>(s.horizon_steps)) + " s)";
  return {};
}

double commandValidForS(const MppiSettings& s) {
  const double step = s.step_s, horizon = step * s.horizon_steps;
  return std::min(horizon, std::max(std::min(5, s.horizon_steps) * step, 2.0 * s.control_period_s));
}

std::string formatSetting(const MppiSettings& settings, const SettingSpec& spec) {
  auto& s = const_cast<MppiSettings&>(settings);
  switch (spec.kind) {
    case SettingKind::kInteger:
      return fmt(*spec.integer(s));
    case SettingKind::kReal:
      return fmt(*spec.real(s));
    case SettingKind::kSeed:
      return std::to_string(*spec.seed(s));
    case SettingKind::kChoice: {
      const int v = spec.get_choice(s);
      return v >= 0 && v < static_cast<int>(spec.choices.size()) ? spec.choices[v] : "?";
    }
    case SettingKind::kDiagonal: {
      Control* c = spec.diagonal(s);
      return "diag(" + fmt(c->thrust) + ", " + fmt(c->body_rate.x) + ", " + fmt(c->body_rate.y) + ", " +
             fmt(c->body_rate.z) + ")";
    }
  }
  return {};
}

std::string settingsMarkdownTable(const MppiSettings& s) {
  std::ostringstream os;
  os << "| setting | symbol | default | valid | meaning |\n| --- | --- | --- | --- | --- |\n";
  for (const SettingSpec& spec : settingSpecs()) {
    os << "| `" << spec.name << "` | " << spec.symbol << " | " << formatSetting(s, spec) << " | " << rangeText(spec)
       << " | " << spec.doc;
    if (spec.unit[0] != '\0') os << " [" << spec.unit << "]";
    os << " |\n";
  }
  return os.str();
}

}  // namespace mppi::core
