#include "core/settings_flags.hpp"

#include "core/drone_model.hpp"
#include "core/preset_settings.hpp"

#include <algorithm>
#include <map>
#include <sstream>
#include <stdexcept>

namespace mppi::core {

std::string settingFlag(const SettingSpec& spec) {
  std::string flag = std::string("--") + spec.name;
  for (char& c : flag)
    if (c == '_') c = '-';
  return flag;
}

std::vector<std::pair<const SettingSpec*, CLI::Option*>> addSettingFlags(CLI::App& app, MppiSettings& target,
                                                                         const std::string& group,
                                                                         const std::vector<std::string>& skip) {
  std::vector<std::pair<const SettingSpec*, CLI::Option*>> flags;
  // A preset that brings its own settings flies with them where a session leaves them unset, so
  // the help shows them beside the defaults ("20 (mrs-x500: 10)"): the defaults alone misled.
  std::vector<std::pair<std::string, MppiSettings>> preset_settings;
  for (const DroneParameters& preset : dronePresets()) {
    MppiSettings own = target;
    if (applyPresetSettings(preset.name, &own)) preset_settings.emplace_back(preset.name, own);
  }
  for (const SettingSpec& spec : settingSpecs()) {
    if (std::find(skip.begin(), skip.end(), spec.name) != skip.end()) continue;
    std::ostringstream help;
    help << spec.doc;
    if (spec.symbol[0] != '\0') help << " (" << spec.symbol << ")";
    if (spec.unit[0] != '\0') help << " [" << spec.unit << "]";
    if (spec.kind == SettingKind::kChoice) {
      help << ":";
      for (const char* c : spec.choices) help << " " << c;
    } else if (spec.kind != SettingKind::kSeed) {
      help << ", " << (spec.min_exclusive ? "(" : "[") << spec.min << ", " << spec.max << "]";
    }
    const std::string name = settingFlag(spec);
    CLI::Option* option = nullptr;
    switch (spec.kind) {
      case SettingKind::kInteger: option = app.add_option(name, *spec.integer(target), help.str()); break;
      case SettingKind::kReal: option = app.add_option(name, *spec.real(target), help.str()); break;
      case SettingKind::kSeed: option = app.add_option(name, *spec.seed(target), help.str()); break;
      case SettingKind::kChoice: {
        std::map<std::string, int> values;
        for (size_t i = 0; i < spec.choices.size(); ++i) values[spec.choices[i]] = static_cast<int>(i);
        option = app.add_option_function<std::string>(
                        name, [&spec, &target, values](const std::string& v) { spec.set_choice(target, values.at(v)); },
                        help.str())
                     ->check(CLI::IsMember(spec.choices));
        break;
      }
      case SettingKind::kDiagonal: {
        Control* diagonal = spec.diagonal(target);
        help << ", four values: thrust, body rate x, y, z";
        // Every value given reaches the check (a policy of taking the last values let CLI11 pass one
        // through as if it were four); a flag given twice still takes its last four.
        option = app.add_option_function<std::vector<float>>(
                        name,
                        [diagonal, name](const std::vector<float>& v) {
                          if (v.empty() || v.size() % 4 != 0)
                            throw CLI::ValidationError(
                                name, "takes four values (thrust, body rate x, y, z), got " + std::to_string(v.size()));
                          const float* last = v.data() + v.size() - 4;
                          *diagonal = {last[0], {last[1], last[2], last[3]}};
                        },
                        help.str())
                     ->expected(4)
                     ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
        break;
      }
    }
    const std::string default_value = formatSetting(target, spec);
    std::string shown = default_value;
    for (const auto& [preset, own] : preset_settings)
      if (const std::string theirs = formatSetting(own, spec); theirs != default_value)
        shown += " (" + preset + ": " + theirs + ")";
    option->default_str(shown)->group(group);
    flags.emplace_back(&spec, option);
  }
  return flags;
}

std::vector<std::string> givenSettings(const std::vector<std::pair<const SettingSpec*, CLI::Option*>>& flags) {
  std::vector<std::string> names;
  for (const auto& [spec, option] : flags)
    if (option->count() > 0) names.push_back(spec->name);
  return names;
}

CLI::Option* addSettingsPresetFlag(CLI::App& app, std::string& name) {
  std::string help = "start from a named set of settings (every setting sent; given setting flags win):";
  std::vector<std::string> names;
  for (const auto& p : namedSettingsPresets()) {
    help += std::string(" ") + p.name + " = " + p.doc + ";";
    names.emplace_back(p.name);
  }
  help.pop_back();
  return app.add_option("--settings-preset", name, help)->check(CLI::IsMember(names));
}

namespace {

void copySetting(const SettingSpec& spec, MppiSettings& from, MppiSettings& to) {
  switch (spec.kind) {
    case SettingKind::kInteger:
      *spec.integer(to) = *spec.integer(from);
      break;
    case SettingKind::kReal:
      *spec.real(to) = *spec.real(from);
      break;
    case SettingKind::kDiagonal:
      *spec.diagonal(to) = *spec.diagonal(from);
      break;
    case SettingKind::kSeed:
      *spec.seed(to) = *spec.seed(from);
      break;
    case SettingKind::kChoice:
      spec.set_choice(to, spec.get_choice(from));
      break;
  }
}

}  // namespace

std::vector<std::string> resolveSettings(const std::string& preset_name,
                                         const std::vector<std::pair<const SettingSpec*, CLI::Option*>>& flags,
                                         MppiSettings& settings, const std::vector<std::string>& skip) {
  if (preset_name.empty()) return givenSettings(flags);
  const NamedSettings* preset = findNamedSettings(preset_name);
  if (!preset) throw std::invalid_argument("unknown settings preset '" + preset_name + "'");
  MppiSettings resolved = preset->make();
  for (const auto& [spec, option] : flags)
    if (option->count() > 0) copySetting(*spec, settings, resolved);
  settings = resolved;
  std::vector<std::string> all;
  for (const SettingSpec& spec : settingSpecs())
    if (std::find(skip.begin(), skip.end(), spec.name) == skip.end()) all.emplace_back(spec.name);
  return all;
}

}  // namespace mppi::core
