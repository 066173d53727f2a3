#pragma once
// Command-line flags for every controller setting, generated from core::settingSpecs():
// `--horizon-steps 20`, `--noise-variance 4 3.5 3.5 1.5`. The server sets its session defaults
// with them, mppi-sim its per-session overrides.
#include <CLI/CLI.hpp>
#include <utility>
#include <vector>

#include "core/mppi_settings.hpp"

namespace mppi::core {

/// The flag of a setting: its name with '-' for '_'.
std::string settingFlag(const SettingSpec& spec);

/// Adds one flag per setting writing into `target` (shown defaults from its current values) and
/// returns them, so that a caller can tell which ones were given (option->count() > 0).
/// `skip` names settings that get no flag.
std::vector<std::pair<const SettingSpec*, CLI::Option*>> addSettingFlags(CLI::App& app, MppiSettings& target,
                                                                         const std::string& group,
                                                                         const std::vector<std::string>& skip = {});

/// The names of the settings whose flags were given on the command line (after parsing).
std::vector<std::string> givenSettings(const std::vector<std::pair<const SettingSpec*, CLI::Option*>>& flags);

/// `--settings-preset NAME` (core::namedSettingsPresets()) writing the name into `name`.
CLI::Option* addSettingsPresetFlag(CLI::App& app, std::string& name);

/// After parsing: with a named preset, `settings` becomes that preset with the given flags on top
/// and every setting but those in `skip` is sent (returned as the overrides); without one, the
/// given flags alone. Throws std::invalid_argument for an unknown name.
std::vector<std::string> resolveSettings(const std::string& preset_name,
                                         const std::vector<std::pair<const SettingSpec*, CLI::Option*>>& flags,
                                         MppiSettings& settings, const std::vector<std::string>& skip = {});

}  // namespace mppi::core
