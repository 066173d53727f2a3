// Honest statistics: the crash kinds that end a simulated flight, and generated tracks that keep
// their waypoints above the ground.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "core/track.hpp"
#include "sim_client/flight_runner.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

/// In the test's temporary folder, named after this process: two suites running at once (CI's
/// stress runs) must not write each other's files.
std::string uniqueTempPath(const std::string& name) {
  return testing::TempDir() + "/mppi-" + std::to_string(::getpid()) + "-" + name;
}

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
  core::State lost = test::stateAt({0, 0, 5});
  lost.velocity.x = NAN;
  EXPECT_EQ(sim::crashOf(lost, b), "non-finite");
}

TEST(FlightCrash, TumblingIsATiltPastTheLimitForLongerThanAllowedNotADive) {
  auto tilted = [](float deg) {
    core::State x = test::stateAt({0, 0, 5});
    const float a = deg * 3.14159265f / 180.0f;
    x.orientation = core::Quat{std::cos(0.5f * a), std::sin(0.5f * a), 0.0f, 0.0f};
    return x;
  };
  sim::TumbleWatch watch(120.0f, 1.5f);
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(watch.update(tilted(170.0f), 0.01f));  // a 1 s dive
  EXPECT_FALSE(watch.update(tilted(30.0f), 0.01f));                                 // level again: reset
  for (int i = 0; i < 149; ++i) EXPECT_FALSE(watch.update(tilted(130.0f), 0.01f));
  bool crashed = false;
  for (int i = 0; i < 3; ++i) crashed = watch.update(tilted(130.0f), 0.01f) || crashed;  // past 1.5 s
  EXPECT_TRUE(crashed);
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
  const std::string path = uniqueTempPath("track.json");
  core::saveTrack(t, path);
  const core::Track back = core::loadTrack(path);
  EXPECT_EQ(back.bounds.ground_z, -1.0f);
  EXPECT_EQ(back.bounds.box_min.x, -10.0f);
  EXPECT_EQ(back.bounds.box_max.z, 14.0f);
  t.waypoints.push_back({1, 1, -2});
  core::saveTrack(t, path);
  EXPECT_THROW(core::loadTrack(path), std::runtime_error);
}

TEST(TrackFile, ObstaclesOfEveryShapeRoundTripAndBadOnesAreNamed) {
  core::Track t;
  t.name = "obstacles";
  t.start = {0, 0, 3};
  t.waypoints = {{4, 0, 3}};
  t.bounds = core::boundsAround(t, 10.0f);
  t.obstacles = {core::Obstacle::cylinder(2, 0, 0.5f), core::Obstacle::cylinder(2, 1, 0.5f, 0, 4),
                 core::Obstacle::sphere({1, 2, 3}, 0.25f), core::Obstacle::box({1, -1, 0}, {3, 1, 2})};
  const std::string path = uniqueTempPath("obstacles.json");
  core::saveTrack(t, path);
  const core::Track back = core::loadTrack(path);
  ASSERT_EQ(back.obstacles.size(), 4u);
  EXPECT_EQ(back.obstacles[0].shape, core::ObstacleShape::kCylinder);
  EXPECT_EQ(back.obstacles[0].z_max, core::Obstacle{}.z_max);  // no z_range: unbounded
  EXPECT_EQ(back.obstacles[1].z_max, 4.0f);
  EXPECT_EQ(back.obstacles[2].shape, core::ObstacleShape::kSphere);
  EXPECT_EQ(back.obstacles[2].center.z, 3.0f);
  EXPECT_EQ(back.obstacles[3].shape, core::ObstacleShape::kBox);
  EXPECT_EQ(back.obstacles[3].half_size.x, 1.0f);
  EXPECT_EQ(back.obstacles[3].center.z, 1.0f);

  auto refused = [&](const std::string& obstacle) {
    std::ofstream(path) << R"({"start": [0, 0, 3], "waypoints": [[4, 0, 3]], "obstacles": [)" << obstacle << "]}";
    try {
      core::loadTrack(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused(R"({"shape": "cone", "center": [0, 0]})").find("cone"), std::string::npos);
  EXPECT_NE(refused(R"({"shape": "sphere", "center": [0, 0, 1], "radius": -1})").find("radius"), std::string::npos);
  EXPECT_NE(refused(R"({"shape": "box", "min": [1, 0, 0], "max": [0, 1, 1]})").find("below max"), std::string::npos);
  EXPECT_NE(refused(R"({"shape": "cylinder", "center": [0, 0, 1], "radius": 1})").find("[x, y]"), std::string::npos);
  // A misspelt key is named, never ignored (a box given "Max" would otherwise be refused for a
  // missing corner at best, a cylinder's "zrange" ignored at worst).
  EXPECT_NE(refused(R"({"shape": "cylinder", "center": [0, 0], "radius": 1, "zrange": [0, 2]})").find("\"zrange\""),
            std::string::npos);

  // The same at the top level: "obstacle" for "obstacles" flew straight through the pillar.
  std::ofstream(path) << R"({"start": [0, 0, 3], "waypoints": [[4, 0, 3]], "obstacle": []})";
  try {
    core::loadTrack(path);
    ADD_FAILURE() << "a track with an unknown key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key \"obstacle\""), std::string::npos) << e.what();
  }
  std::ofstream(path) << R"([[0, 0, 3]])";
  EXPECT_THROW(core::loadTrack(path), std::runtime_error);
}

TEST(Collision, TheSimulatorTestsTheExactShapes) {
  const std::vector<core::Obstacle> obstacles = {core::Obstacle::sphere({0, 0, 5}, 1.0f),
                                                 core::Obstacle::box({3, 3, 0}, {4, 4, 1})};
  EXPECT_TRUE(sim::insideObstacle(obstacles, {0, 0.9f, 5}));
  EXPECT_FALSE(sim::insideObstacle(obstacles, {0.6f, 0.6f, 5.6f}));  // inside the sphere's cylinder, not the ball
  EXPECT_TRUE(sim::insideObstacle(obstacles, {3.9f, 3.1f, 0.5f}));
  EXPECT_FALSE(sim::insideObstacle(obstacles, {4.1f, 3.5f, 0.5f}));  // no clearance in the simulator
}

}  // namespace
}  // namespace mppi
