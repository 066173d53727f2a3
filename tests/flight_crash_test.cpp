// Honest statistics: the crash kinds that end a simulated flight, and generated tracks that keep
// their waypoints above the ground.
#include <gtest/gtest.h>

#include <cmath>

#include "core/track.hpp"
#include "sim_client/flight_runner.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

TEST(FlightCrash, EachKindIsNamedAndANormalStateIsNone) {
  core::TrackBounds b;
  b.ground_z = 0.0f;
  b.box_min = {-15.0f, -15.0f, -5.0f};
  b.box_max = {15.0f, 15.0f, 25.0f};
  EXPECT_EQ(sim::crashOf(test::stateAt({0, 0, 5}), b), "");
  EXPECT_EQ(sim::crashOf(test::stateAt({0, 0, 0.0f}), b), "ground");    // touching counts
  EXPECT_EQ(sim::crashOf(test::stateAt({0, 0, -76.0f}), b), "ground");  // the tumbler of issue 11
  EXPECT_EQ(sim::crashOf(test::stateAt({16.0f, 0, 5}), b), "box");
  EXPECT_EQ(sim::crashOf(test::stateAt({0, 0, 26.0f}), b), "box");
  core::State tilted = test::stateAt({0, 0, 5});
  tilted.orientation = core::Quat{std::cos(0.5f * 1.6f), std::sin(0.5f * 1.6f), 0.0f, 0.0f};  // 92 deg: still flying
  EXPECT_EQ(sim::crashOf(tilted, b), "");
  tilted.orientation = core::Quat{std::cos(0.5f * 1.8f), std::sin(0.5f * 1.8f), 0.0f, 0.0f};  // 103 deg
  EXPECT_EQ(sim::crashOf(tilted, b), "tilt");
  core::State lost = test::stateAt({0, 0, 5});
  lost.velocity.x = NAN;
  EXPECT_EQ(sim::crashOf(lost, b), "non-finite");
}

TEST(GeneratedTrack, WaypointsStayAboveTheGroundAndTheBoxComesWithTheTrack) {
  core::TrackGeneratorParams g;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const core::Track t = core::generateTrack(g, seed);
    for (const auto& w : t.waypoints) ASSERT_GE(w.z, g.box_min.z + g.min_height_m) << "seed " << seed;
    EXPECT_EQ(t.bounds.ground_z, g.box_min.z);
    EXPECT_EQ(t.bounds.box_max.x, g.box_max.x + g.box_margin_m);
  }
  g.min_height_m = 25.0f;  // above the box: refused
  EXPECT_THROW(core::generateTrack(g, 1), std::invalid_argument);
}

TEST(TrackFile, GroundAndBoxRoundTripAndAWaypointBelowTheGroundIsRefused) {
  core::Track t;
  t.name = "file";
  t.start = {0, 0, 3};
  t.waypoints = {{2, 0, 3}, {2, 2, 4}};
  t.bounds = core::boundsAround(t, 10.0f, -1.0f);
  const std::string path = testing::TempDir() + "/track.json";
  core::saveTrack(t, path);
  const core::Track back = core::loadTrack(path);
  EXPECT_EQ(back.bounds.ground_z, -1.0f);
  EXPECT_EQ(back.bounds.box_min.x, -10.0f);
  EXPECT_EQ(back.bounds.box_max.z, 14.0f);
  t.waypoints.push_back({1, 1, -2});
  core::saveTrack(t, path);
  EXPECT_THROW(core::loadTrack(path), std::runtime_error);
}

}  // namespace
}  // namespace mppi
