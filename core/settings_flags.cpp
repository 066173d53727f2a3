#include "core/settings_flags.hpp"

#include <algorithm>
#include <map>
#include <sstream>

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
        option = app.add_option_function<std::vector<float>>(
                        name, [diagonal](const std::vector<float>& v) { *diagonal = {v[0], {v[1], v[2], v[3]}}; },
                        help.str())
                     ->expected(4);
        break;
      }
    }
    option->default_str(formatSetting(target, spec))->group(group);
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

}  // namespace mppi::core
