#pragma once
// Controller settings with the thesis defaults (Table 5.2); every default is stated once, here
// or in the core cost structs this aggregates. The README's parameter table is generated from
// describeSettings() and checked against it by a test.
#include <cstdint>
#include <string>
#include <vector>

#include "core/rollout.hpp"

namespace mppi {

struct MppiSettings {
  int rollouts = 512;                  ///< K
  /// N. 40 steps (0.4 s) instead of the thesis's 20: a 0.2 s horizon is shorter than the time
  /// the drone needs to brake, and flights on the linear reference overshot (docs/tuning.md).
  int horizon = 40;
  float step_s = 0.01f;                ///< Delta t of the prediction
  /// Time between two iterations (the client's state rate). When it differs from step_s the
  /// nominal sequence is shifted by control_period_s / step_s steps with linear interpolation
  /// (thesis 5.3), so a long horizon costs no extra steps.
  float control_period_s = 0.01f;
  float lambda = 1e-5f;                ///< temperature of Eq. 2.7
  core::Control noise_variance{4.0f, {3.5f, 3.5f, 1.5f}};  ///< diag(Sigma), Eq. 2.5
  core::CostWeights costs;             ///< Eq. 4.2-4.8, 5.1
  float reference_speed_m_s = 6.0f;    ///< speed of the linear waypoint reference (thesis 5.3)
  /// How far the reference may run ahead of the drone's projection on the path; the thesis's
  /// reference is purely time-indexed and leaves a drone that fell behind for good.
  float reference_max_lead_m = 1.5f;
  std::uint64_t seed = 1;              ///< noise seed: same seed, same flight
};

/// Limits checked at the service boundary (they bound memory and compute per session).
struct SettingsLimits {
  static constexpr int kMaxRollouts = 65536;
  static constexpr int kMaxHorizon = 200;
  static constexpr float kMinStep = 1e-3f;
  static constexpr float kMaxStep = 0.1f;
};

/// The thesis's own Table 5.2 values (with the linear reference of 5.3), for comparisons.
MppiSettings thesisTable52Settings();

/// Empty when valid, else a message naming the field (e.g. "settings.rollouts must be ...").
std::string validateSettings(const MppiSettings& s);

struct SettingDescription {
  std::string name;
  std::string symbol;  ///< the thesis's symbol
  std::string value;
  std::string meaning;
};
std::vector<SettingDescription> describeSettings(const MppiSettings& s);
/// The markdown parameter table of the README.
std::string settingsMarkdownTable(const MppiSettings& s);

}  // namespace mppi
