#include "server/mppi/mppi_settings.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#ifndef MPPI_SOURCE_DIR
#error "MPPI_SOURCE_DIR must point at the repository root"
#endif

namespace mppi {
namespace {

TEST(MppiSettings, DefaultsAreValid) { EXPECT_EQ(validateSettings(MppiSettings{}), ""); }

TEST(MppiSettings, InvalidValuesNameTheField) {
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
}

TEST(MppiSettings, ReadmeParameterTableMatchesTheDefaults) {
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
}  // namespace mppi
