#include "server/mppi/mppi_settings.hpp"

#include <cmath>
#include <sstream>

namespace mppi {
namespace {

bool finiteNonNegative(float v) { return std::isfinite(v) && v >= 0.0f; }
bool finiteNonNegative(const core::Control& c) {
  return finiteNonNegative(c.thrust) && finiteNonNegative(c.body_rate.x) &&
         finiteNonNegative(c.body_rate.y) && finiteNonNegative(c.body_rate.z);
}

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
std::string fmt(const core::Control& c) {
  return "(" + fmt(c.thrust) + ", " + fmt(c.body_rate.x) + ", " + fmt(c.body_rate.y) + ", " +
         fmt(c.body_rate.z) + ")";
}

}  // namespace

MppiSettings thesisTable52Settings() {
  MppiSettings s;
  s.horizon = 20;
  s.costs.input.r = {0.01f, {0.2f, 0.2f, 0.2f}};
  s.costs.input.r_delta = {0.01f, {0.2f, 0.2f, 0.2f}};
  s.costs.tracking.velocity = 0.1f;
  return s;
}

std::string validateSettings(const MppiSettings& s) {
  if (s.rollouts < 1 || s.rollouts > SettingsLimits::kMaxRollouts)
    return "settings.rollouts must be in [1, " + std::to_string(SettingsLimits::kMaxRollouts) + "]";
  if (s.horizon < 1 || s.horizon > SettingsLimits::kMaxHorizon)
    return "settings.horizon_steps must be in [1, " + std::to_string(SettingsLimits::kMaxHorizon) + "]";
  if (!std::isfinite(s.step_s) || s.step_s < SettingsLimits::kMinStep || s.step_s > SettingsLimits::kMaxStep)
    return "settings.step_s must be in [0.001, 0.1]";
  if (!std::isfinite(s.control_period_s) || s.control_period_s < SettingsLimits::kMinStep ||
      s.control_period_s > s.step_s * static_cast<float>(s.horizon))
    return "settings.control_period_s must be in [0.001, horizon_steps * step_s]";
  if (!std::isfinite(s.lambda) || s.lambda <= 0.0f) return "settings.lambda must be finite and > 0";
  if (!finiteNonNegative(s.noise_variance)) return "settings.noise_variance must be finite and >= 0";
  const auto& c = s.costs;
  if (!finiteNonNegative(c.input.r)) return "settings.input_weight must be finite and >= 0";
  if (!finiteNonNegative(c.input.r_delta)) return "settings.input_change_weight must be finite and >= 0";
  if (!finiteNonNegative(c.tracking.position) || !finiteNonNegative(c.tracking.orientation) ||
      !finiteNonNegative(c.tracking.velocity) || !finiteNonNegative(c.tracking.body_rate))
    return "settings.tracking weights must be finite and >= 0";
  if (!finiteNonNegative(c.waypoint.reward)) return "settings.waypoint_reward must be finite and >= 0";
  if (!std::isfinite(c.waypoint.radius_m) || c.waypoint.radius_m <= 0.0f)
    return "settings.waypoint_radius_m must be finite and > 0";
  if (!finiteNonNegative(c.obstacle.collision_cost)) return "settings.collision_cost must be finite and >= 0";
  if (!finiteNonNegative(c.obstacle.clearance_m)) return "settings.obstacle_clearance_m must be finite and >= 0";
  if (!std::isfinite(s.reference_speed_m_s) || s.reference_speed_m_s <= 0.0f || s.reference_speed_m_s > 50.0f)
    return "settings.reference_speed_m_s must be in (0, 50]";
  if (!std::isfinite(s.reference_max_lead_m) || s.reference_max_lead_m <= 0.0f)
    return "settings.reference_max_lead_m must be finite and > 0";
  return {};
}

std::vector<SettingDescription> describeSettings(const MppiSettings& s) {
  const auto& c = s.costs;
  return {
      {"rollouts", "K", fmt(s.rollouts), "rollouts per iteration"},
      {"horizon_steps", "N", fmt(s.horizon), "prediction steps"},
      {"step_s", "Δt", fmt(s.step_s), "prediction step [s]"},
      {"control_period_s", "", fmt(s.control_period_s), "time between iterations [s]; the nominal shifts by this much"},
      {"lambda", "λ", fmt(s.lambda), "softmax temperature (Eq. 2.7)"},
      {"noise_variance", "Σ", "diag" + fmt(s.noise_variance), "noise covariance of (F_t, ω_x, ω_y, ω_z)"},
      {"input_weight", "R", "diag" + fmt(c.input.r), "input weight (Eq. 4.2; thrust as offset from hover)"},
      {"input_change_weight", "R_Δ", "diag" + fmt(c.input.r_delta), "input-change weight (Eq. 4.2)"},
      {"tracking_position_weight", "c_p^ref", fmt(c.tracking.position), "reference position weight (Eq. 4.4)"},
      {"tracking_orientation_weight", "c_q^ref", fmt(c.tracking.orientation), "reference attitude weight (Eq. 4.4, 4.7)"},
      {"tracking_velocity_weight", "c_v^ref", fmt(c.tracking.velocity), "reference velocity weight (Eq. 4.4)"},
      {"tracking_body_rate_weight", "c_ω^ref", fmt(c.tracking.body_rate), "reference body-rate weight (Eq. 4.4)"},
      {"waypoint_reward", "c_w", fmt(c.waypoint.reward), "reward for entering a waypoint neighbourhood (Eq. 4.8)"},
      {"waypoint_radius_m", "d_w", fmt(c.waypoint.radius_m), "waypoint neighbourhood radius [m]"},
      {"collision_cost", "c_obs", fmt(c.obstacle.collision_cost), "cost per state in an obstacle (Eq. 5.1)"},
      {"obstacle_clearance_m", "", fmt(c.obstacle.clearance_m), "added to every obstacle radius [m]"},
      {"reference_speed_m_s", "", fmt(s.reference_speed_m_s), "speed of the linear waypoint reference [m/s]"},
      {"reference_max_lead_m", "", fmt(s.reference_max_lead_m), "how far the reference may lead the drone [m]"},
      {"seed", "", fmt(static_cast<double>(s.seed)), "noise seed"},
  };
}

std::string settingsMarkdownTable(const MppiSettings& s) {
  std::ostringstream os;
  os << "| setting | symbol | default | meaning |\n| --- | --- | --- | --- |\n";
  for (const auto& d : describeSettings(s))
    os << "| `" << d.name << "` | " << d.symbol << " | " << d.value << " | " << d.meaning << " |\n";
  return os.str();
}

}  // namespace mppi
