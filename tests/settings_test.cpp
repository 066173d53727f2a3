#include "core/mppi_settings.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#ifndef MPPI_SOURCE_DIR
#error "MPPI_SOURCE_DIR must point at the repository root"
#endif

namespace mppi::core {
namespace {

TEST(MppiSettingsTable, DefaultsAreValid) { EXPECT_EQ(validateSettings(MppiSettings{}), ""); }

TEST(MppiSettingsTable, InvalidValuesNameTheField) {
  MppiSettings s;
  s.rollouts = 0;
  EXPECT_NE(validateSettings(s).find("settings.rollouts"), std::string::npos);
  s = {};
  s.lambda = -1.0f;
  EXPECT_NE(validateSettings(s).find("settings.lambda"), std::string::npos);
  s = {};
  s.noise_variance.body_rate.y = NAN;
  EXPECT_NE(validateSettings(s).find("settings.noise_variance"), std::string::npos);
  s = {};
  s.control_period_s = 1.0f;  // longer than the horizon
  EXPECT_NE(validateSettings(s).find("settings.control_period_s"), std::string::npos);
  s = {};
  s.course_flight_time_scale = 0.5f;  // faster than time-optimal
  EXPECT_NE(validateSettings(s).find("settings.course_flight_time_scale"), std::string::npos);
  s.course_flight_time_scale = 1e-30f;  // its velocities would overflow
  EXPECT_NE(validateSettings(s).find("settings.course_flight_time_scale"), std::string::npos);
  s.course_flight_time_scale = 1.0f;
  EXPECT_EQ(validateSettings(s), "");
}

TEST(MppiSettingsTable, ACommandStaysValidForTwoControlPeriodsAndNoLongerThanThePlan) {
  MppiSettings s;  // 20 steps of 0.05 s, 0.01 s period: five steps
  s.step_s = 0.05f;
  s.horizon_steps = 20;
  s.control_period_s = 0.01f;
  EXPECT_NEAR(commandValidForS(s), 0.25, 1e-6);
  s.step_s = 0.02f;  // the fuzzer's case: five steps (0.1 s) are shorter than the period
  s.control_period_s = 0.3f;
  ASSERT_EQ(validateSettings(s), "");
  EXPECT_NEAR(commandValidForS(s), 0.4, 1e-6);  // the whole plan, two periods would be 0.6 s
  s.horizon_steps = 3;                          // a plan shorter than five steps
  s.control_period_s = 0.01f;
  EXPECT_NEAR(commandValidForS(s), 0.06, 1e-6);
}

TEST(MppiSettingsTable, EveryRowHasAUniqueNameAnAccessorAndADefaultInsideItsRange) {
  std::set<std::string> names;
  for (const SettingSpec& spec : settingSpecs()) {
    EXPECT_TRUE(names.insert(spec.name).second) << spec.name;
    EXPECT_EQ(findSetting(spec.name), &spec);
    EXPECT_FALSE(formatSetting(MppiSettings{}, spec).empty()) << spec.name;
  }
  EXPECT_EQ(findSetting("no_such_setting"), nullptr);
  EXPECT_THROW(settingSpec("no_such_setting"), std::out_of_range);
}

// Finite but huge values used to pass and poison a session; each bounded setting rejects them.
TEST(MppiSettingsTable, HugeTinyAndNonFiniteValuesAreRejectedByName) {
  for (const SettingSpec& spec : settingSpecs()) {
    if (spec.kind != SettingKind::kReal && spec.kind != SettingKind::kDiagonal) continue;
    for (float bad : {1e38f, -1e38f, NAN, INFINITY, -INFINITY, static_cast<float>(spec.max) * 2.0f + 1.0f}) {
      MppiSettings s;
      if (spec.kind == SettingKind::kReal)
        *spec.real(s) = bad;
      else
        spec.diagonal(s)->body_rate.x = bad;
      EXPECT_NE(validateSettings(s).find(std::string("settings.") + spec.name), std::string::npos)
          << spec.name << " = " << bad;
    }
  }
}

TEST(MppiSettingsTable, ReadmeParameterTableMatchesTheDefaults) {
  std::ifstream in(std::string(MPPI_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in) << "README.md not found";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string table = settingsMarkdownTable(MppiSettings{});
  EXPECT_NE(ss.str().find(table), std::string::npos)
      << "README.md's parameter table is out of date; regenerate it with "
         "`mppi-server --print-settings-table`:\n"
      << table;
}

}  // namespace
}  // namespace mppi::core
