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
  int horizon = 20;                    ///< N
  float step_s = 0.01f;                ///< Delta t (= control period, 100 Hz)
  float lambda = 1e-5f;                ///< temperature of Eq. 2.7
  core::Control noise_variance{4.0f, {3.5f, 3.5f, 1.5f}};  ///< diag(Sigma), Eq. 2.5
  core::CostWeights costs;             ///< Eq. 4.2-4.8, 5.1
  float reference_speed_m_s = 4.0f;    ///< speed of the linear waypoint reference (thesis 5.3)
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
