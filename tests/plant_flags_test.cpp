// The plant flags of mppi-sim and mppi-experiment: a flag that takes several values refuses
// fewer or more, also under the executables' "a flag given twice takes its last value" policy.
#include <gtest/gtest.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_client/plant_flags.hpp"

namespace mppi::sim {
namespace {

/// The realistic plant reads its airframe file: by an absolute path, as ctest runs elsewhere.
const std::string kAirframe = std::string(MPPI_SOURCE_DIR) + "/data/airframes/thesis-sim.json";

/// The message parsePlant throws with, or "accepted".
template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

PlantOptions parsePlant(std::vector<std::string> args, const std::string& preset = "thesis-sim") {
  CLI::App app;
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);  // as the executables
  PlantFlags flags;
  addPlantFlags(app, flags);
  args.insert(args.begin(), "test");  // argv[0]
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  std::optional<core::DroneParameters> model;
  return plantOptions(flags, preset, &model);
}

TEST(PlantFlags, WindAndGustsTakeTheirValuesWholeAndTheLastSetWhenGivenTwice) {
  // One value was read as wind (1, ?, ?) from past the end of the list.
  const std::vector<std::string> realistic = {"--plant", "realistic", "--airframe", kAirframe};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), realistic.begin(), realistic.end());
    return more;
  };
  EXPECT_NE(refusal([&] { parsePlant(with({"--wind", "1"})); }).find("--wind takes three values"), std::string::npos);
  EXPECT_NE(refusal([&] { parsePlant(with({"--wind", "1", "2", "3", "4"})); }).find("got 4"), std::string::npos);
  EXPECT_NE(refusal([&] { parsePlant(with({"--gusts", "1"})); }).find("--gusts takes two values"), std::string::npos);
  const PlantOptions o = parsePlant(with({"--wind", "1", "2", "3", "--wind", "4", "5", "6", "--gusts", "0.5", "3"}));
  EXPECT_FLOAT_EQ(o.wind_m_s.x, 4.0f);
  EXPECT_FLOAT_EQ(o.wind_m_s.z, 6.0f);
  EXPECT_FLOAT_EQ(o.gust_std_m_s, 0.5f);
  EXPECT_FLOAT_EQ(o.gust_time_s, 3.0f);
  const PlantOptions calm = parsePlant({});
  EXPECT_FLOAT_EQ(calm.wind_m_s.x, 0.0f);
  EXPECT_FLOAT_EQ(calm.gust_time_s, 2.0f);
}

}  // namespace
}  // namespace mppi::sim

namespace mppi::sim {
namespace {

TEST(PlantFlags, APresetsOwnAirframeIsFoundFromAnyFolderAndAnUnknownPresetIsNamed) {
  // ctest runs in the build tree, not the checkout's root, where data/airframes/ is relative to.
  const PlantOptions o = parsePlant({"--plant", "realistic"}, "mrs-x500");
  ASSERT_TRUE(o.airframe.has_value());
  EXPECT_GT(o.airframe->mass_kg, 1.0f);  // the x500 (2 kg), not the thesis drone (0.85 kg)
  EXPECT_NE(refusal([] {
              parsePlant({"--plant", "realistic"}, "no-such-drone");
            }).find("unknown drone preset 'no-such-drone' (presets: thesis-sim, mrs-x500)"),
            std::string::npos);
}

}  // namespace
}  // namespace mppi::sim
