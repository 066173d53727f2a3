// Named settings presets (thesis Tables 5.2 and 5.7) as the simulator clients resolve them: the
// preset whole, the given flags on top, every setting sent.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/preset_settings.hpp"
#include "core/settings_flags.hpp"

namespace mppi::core {
namespace {

struct Parsed {
  MppiSettings settings;
  std::vector<std::string> overrides;
};

/// `take_last`: as mppi-sim and mppi-experiment parse (a flag given twice takes its last value).
Parsed parse(std::vector<std::string> args, bool take_last = false) {
  CLI::App app;
  if (take_last) app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  Parsed out;
  std::string preset;
  addSettingsPresetFlag(app, preset);
  const auto flags = addSettingFlags(app, out.settings, "settings", {"seed"});
  args.insert(args.begin(), "test");  // argv[0]
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  out.overrides = resolveSettings(preset, flags, out.settings, {"seed"});
  return out;
}

TEST(SettingsPresets, Table57IsSentWholeWithTheGivenFlagsOnTop) {
  const Parsed p = parse({"--settings-preset", "thesis-table57", "--rollouts", "1024"});
  EXPECT_EQ(p.settings.horizon_steps, 15);
  EXPECT_FLOAT_EQ(p.settings.step_s, 0.1f);
  EXPECT_FLOAT_EQ(p.settings.lambda, 1e-3f);
  EXPECT_FLOAT_EQ(p.settings.reference_max_lead_m, 1.5f);  // Table 5.7 itself, not the x500 preset's 3 m
  EXPECT_EQ(p.settings.input_init, InputInit::kPrimitive);
  EXPECT_EQ(p.settings.rollouts, 1024);                      // the flag wins
  EXPECT_EQ(p.overrides.size(), settingSpecs().size() - 1);  // everything but the seed
  EXPECT_EQ(std::find(p.overrides.begin(), p.overrides.end(), "seed"), p.overrides.end());
}

TEST(SettingsPresets, WithoutAPresetOnlyTheGivenFlagsAreSent) {
  const Parsed p = parse({"--lambda", "5"});
  EXPECT_FLOAT_EQ(p.settings.lambda, 5.0f);
  EXPECT_EQ(p.overrides, std::vector<std::string>{"lambda"});
}

TEST(SettingFlags, AFourValueFlagTakesExactlyFourValuesAndTheLastFourWhenGivenTwice) {
  for (const bool take_last : {false, true}) {
    SCOPED_TRACE(take_last ? "take last" : "default policy");
    // Taking the last values once let one value through as if it were four (read past its end).
    EXPECT_THROW(parse({"--noise-variance", "4"}, take_last), CLI::ParseError);
    EXPECT_THROW(parse({"--noise-variance", "4", "3.5"}, take_last), CLI::ParseError);
    EXPECT_THROW(parse({"--noise-variance", "1", "2", "3", "4", "5"}, take_last), CLI::ParseError);
    const Parsed p = parse({"--noise-variance", "1", "2", "3", "4", "--noise-variance", "5", "6", "7", "8"}, take_last);
    EXPECT_FLOAT_EQ(p.settings.noise_variance.thrust, 5.0f);
    EXPECT_FLOAT_EQ(p.settings.noise_variance.body_rate.x, 6.0f);
    EXPECT_FLOAT_EQ(p.settings.noise_variance.body_rate.z, 8.0f);
  }
}

TEST(SettingsPresets, Table52IsTheThesisSimulation) {
  const Parsed p = parse({"--settings-preset", "thesis-table52"});
  EXPECT_FLOAT_EQ(p.settings.lambda, 1e-5f);
  EXPECT_FLOAT_EQ(p.settings.costs.primitive.position, 800.0f);
  EXPECT_EQ(validateSettings(p.settings), "");
}

TEST(SettingsPresets, AnUnknownNameIsRefusedByTheFlag) {
  EXPECT_THROW(parse({"--settings-preset", "table-99"}), CLI::ValidationError);
  EXPECT_EQ(findNamedSettings("table-99"), nullptr);
}

TEST(SettingsPresets, TheX500PresetStartsFromTable57) {
  MppiSettings x500;
  ASSERT_TRUE(applyPresetSettings("mrs-x500", &x500));
  const MppiSettings table57 = findNamedSettings("thesis-table57")->make();
  EXPECT_FLOAT_EQ(x500.step_s, table57.step_s);
  EXPECT_FLOAT_EQ(x500.costs.waypoint.distance_weight, table57.costs.waypoint.distance_weight);
  // Beyond Table 5.7 (docs/realistic-plant.md): the x500's own horizon, lambda, leash and tail.
  EXPECT_EQ(x500.horizon_steps, 10);
  EXPECT_FLOAT_EQ(x500.lambda, 10.0f);
  EXPECT_FLOAT_EQ(x500.reference_max_lead_m, 3.0f);
  EXPECT_EQ(x500.input_init, InputInit::kRepeatLast);
}

TEST(SettingsPresets, X500CloseTrackingIsTheX500PresetWithItsSearchWidened) {
  const Parsed p = parse({"--settings-preset", "x500-close-tracking"});
  MppiSettings x500;
  ASSERT_TRUE(applyPresetSettings("mrs-x500", &x500));
  EXPECT_FLOAT_EQ(p.settings.step_s, x500.step_s);
  EXPECT_EQ(p.settings.input_init, x500.input_init);
  EXPECT_EQ(p.settings.reference, ReferenceKind::kLinear);
  EXPECT_FLOAT_EQ(p.settings.costs.waypoint.distance_weight, x500.costs.waypoint.distance_weight);
  EXPECT_FLOAT_EQ(p.settings.lambda, 1.0f);
  EXPECT_EQ(p.settings.horizon_steps, 8);
  EXPECT_EQ(p.settings.rollouts, 2048);
  EXPECT_FLOAT_EQ(p.settings.noise_variance.thrust, 2.0f * x500.noise_variance.thrust);
  EXPECT_FLOAT_EQ(p.settings.noise_variance.body_rate.x, 2.0f * x500.noise_variance.body_rate.x);
  EXPECT_FLOAT_EQ(p.settings.reference_max_lead_m, 100.0f);  // the thesis's reference: no leash
  EXPECT_EQ(validateSettings(p.settings), "");
}

}  // namespace
}  // namespace mppi::core

namespace mppi::core {
namespace {

TEST(SettingFlags, TheHelpShowsADronePresetsOwnValueBesideTheDefault) {
  // A session of the x500 flies N 10, not the 20 the help showed alone.
  CLI::App app;
  MppiSettings settings;
  addSettingFlags(app, settings, "settings", {"seed"});
  const std::string help = app.help();
  EXPECT_NE(help.find("--horizon-steps INT=20 (mrs-x500: 10)"), std::string::npos) << help;
  EXPECT_NE(help.find("--reference TEXT:{linear,primitive}=primitive (mrs-x500: linear)"), std::string::npos);
  // Where the preset keeps the default, nothing is added.
  EXPECT_NE(help.find("--rollouts INT=512 "), std::string::npos);
  EXPECT_EQ(help.find("--rollouts INT=512 (mrs-x500"), std::string::npos);
}

}  // namespace
}  // namespace mppi::core
