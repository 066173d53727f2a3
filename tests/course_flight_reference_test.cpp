// The course-flight reference (server/mppi/course_flight_reference.hpp) on a made-up flight: it
// is sampled by its clock, slowed by the time scale; the clock waits at a waypoint not yet
// passed; a drone that keeps it waiting, or moves away, is turned back by the fallback and then
// flies on along the flight; past the end it goes on at speed until the last waypoint is passed;
// a flight is flown only from its own start.
#include "server/mppi/course_flight_reference.hpp"

#include <gtest/gtest.h>

#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

using core::Vec3;

const std::vector<Vec3> kWaypoints = {{2, 0, 5}, {4, 0, 5}, {6, 0, 5}};

/// 2 m/s along x from the origin for 3 s (a sample every 10 ms), passing kWaypoints at 1, 2, 3 s.
CourseFlightMatch straightFlight() {
  CourseFlightMatch f;
  f.flight_id = 7;
  f.tolerance_m = 0.45;
  f.time_step_s = 0.01f;
  for (int k = 0; k <= 300; ++k) {
    core::State s = test::stateAt({0.02f * static_cast<float>(k), 0, 5});
    s.velocity = {2, 0, 0};
    f.states.push_back(s);
  }
  f.waypoint_times_s = {1.0f, 2.0f, 3.0f};
  return f;
}

/// A fallback that records where it was made and stands at a marker position.
struct RecordingFallback {
  int* calls;
  int* first_waypoint;
  std::unique_ptr<ReferenceTrajectory> operator()(const core::State&, int first) const {
    ++*calls;
    *first_waypoint = first;
    struct Standing final : ReferenceTrajectory {
      void holdAtWaypoint(int) override {}
      void advance(const core::State&, float) override {}
      void sample(float, int count, core::State* out) const override {
        for (int j = 0; j < count; ++j) out[j] = test::stateAt({-100, 0, 0});
      }
      ReferenceStatus status() const override { return {ReferenceStatus::Kind::kPrimitive, 42}; }
    };
    return std::make_unique<Standing>();
  }
};

TEST(CourseFlightReference, SamplesTheFlightByItsClockSlowedByTheTimeScale) {
  int calls = 0, first = -1;
  CourseFlightReference ref(straightFlight(), kWaypoints, 2.0f, RecordingFallback{&calls, &first});
  core::State out[3];
  ref.sample(0.1f, 3, out);
  // 0.1 s of a flight flown twice as slow is 0.05 s of the solved one: 0.1 m, at half its speed.
  EXPECT_NEAR(out[0].position.x, 0.1f, 1e-5f);
  EXPECT_NEAR(out[2].position.x, 0.3f, 1e-5f);
  EXPECT_NEAR(out[0].velocity.x, 1.0f, 1e-5f);
  for (int k = 0; k < 50; ++k) ref.advance(test::stateAt({0, 0, 5}), 0.01f);
  EXPECT_NEAR(ref.clock(), 0.5f, 1e-4f);
  ref.sample(0.0f, 1, out);
  EXPECT_NEAR(out[0].position.x, 0.5f, 1e-4f);
  EXPECT_EQ(ref.status().kind, ReferenceStatus::Kind::kCourseFlight);
  EXPECT_EQ(ref.status().primitive_id, 7);
  EXPECT_FALSE(ref.startStateTarget().active);
  EXPECT_FALSE(ref.inputAhead(0.1f).has_value());
}

TEST(CourseFlightReference, TheClockWaitsAtAWaypointNotPassedWhileItsSamplesRunOn) {
  int calls = 0, first = -1;
  CourseFlightReference ref(straightFlight(), kWaypoints, 1.0f, RecordingFallback{&calls, &first});
  const core::State drone = test::stateAt({1.8f, 0, 5});
  for (int k = 0; k < 130; ++k) ref.advance(drone, 0.01f);  // 1.3 s; the first waypoint is at 1.0 s
  EXPECT_NEAR(ref.clock(), 1.0f, 1e-4f);
  core::State out[2];
  ref.sample(0.1f, 2, out);
  EXPECT_NEAR(out[1].position.x, 2.4f, 1e-4f);  // beyond the waypoint: the drone is pulled through
  EXPECT_NEAR(out[1].velocity.x, 2.0f, 1e-5f);
  ref.holdAtWaypoint(1);  // passed: the clock runs on, to the next waypoint's time
  for (int k = 0; k < 30; ++k) ref.advance(drone, 0.01f);
  EXPECT_NEAR(ref.clock(), 1.3f, 1e-4f);
  EXPECT_EQ(calls, 0);
}

TEST(CourseFlightReference, ADroneThatKeepsTheClockWaitingIsTurnedBackByTheFallbackThenFliesOn) {
  int calls = 0, first = -1;
  CourseFlightReference ref(straightFlight(), kWaypoints, 1.0f, RecordingFallback{&calls, &first});
  ref.holdAtWaypoint(1);
  const core::State drone = test::stateAt({3, 3, 5});  // hovering nowhere near the second waypoint
  const int steps = static_cast<int>((2.0f + CourseFlightReference::kMissedAfterS) / 0.01f);
  for (int k = 0; k < steps - 2; ++k) ref.advance(drone, 0.01f);
  EXPECT_FALSE(ref.fellBack());
  for (int k = 0; k < 4; ++k) ref.advance(drone, 0.01f);
  ASSERT_TRUE(ref.fellBack());
  EXPECT_EQ(ref.misses(), 1);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(first, 1);  // from the waypoint missed on
  core::State out[1];
  ref.sample(0.1f, 1, out);
  EXPECT_FLOAT_EQ(out[0].position.x, -100.0f);
  EXPECT_EQ(ref.status().primitive_id, 42);
  // Passed at last: the flight again, from that waypoint's time.
  ref.holdAtWaypoint(2);
  ref.advance(test::stateAt({4, 0, 5}), 0.01f);
  EXPECT_FALSE(ref.fellBack());
  EXPECT_NEAR(ref.clock(), 2.01f, 1e-4f);
  EXPECT_EQ(ref.status().kind, ReferenceStatus::Kind::kCourseFlight);
}

TEST(CourseFlightReference, ADroneMovingAwayFromTheWaypointItWaitsForHasMissedIt) {
  int calls = 0, first = -1;
  CourseFlightReference ref(straightFlight(), kWaypoints, 1.0f, RecordingFallback{&calls, &first});
  core::State drone = test::stateAt({1.5f, 1.5f, 5});
  drone.velocity = {0, 2, 0};                               // past it sideways, going on
  for (int k = 0; k < 100; ++k) ref.advance(drone, 0.01f);  // up to the first waypoint's time
  EXPECT_FALSE(ref.fellBack());
  for (int k = 0; k < 12; ++k) ref.advance(drone, 0.01f);
  EXPECT_TRUE(ref.fellBack());
  EXPECT_EQ(first, 0);
}

TEST(CourseFlightReference, PastItsEndItGoesOnAtSpeedUntilTheLastWaypointIsPassedThenStands) {
  int calls = 0, first = -1;
  CourseFlightReference ref(straightFlight(), kWaypoints, 1.0f, RecordingFallback{&calls, &first});
  ref.holdAtWaypoint(2);
  for (int k = 0; k < 300; ++k) ref.advance(test::stateAt({5.9f, 0, 5}), 0.01f);
  core::State out[2];
  ref.sample(0.1f, 2, out);  // beyond the end at 3 s: on at 2 m/s
  EXPECT_NEAR(out[1].position.x, 6.4f, 1e-3f);
  EXPECT_NEAR(out[1].velocity.x, 2.0f, 1e-5f);
  ref.holdAtWaypoint(3);  // every waypoint passed
  ref.advance(test::stateAt({6.1f, 0, 5}), 0.01f);
  ref.sample(0.1f, 1, out);
  EXPECT_NEAR(out[0].position.x, 6.0f, 1e-4f);
  EXPECT_FLOAT_EQ(core::norm(out[0].velocity), 0.0f);
  EXPECT_EQ(calls, 0);
}

TEST(CourseFlightReference, IsFlownOnlyFromItsOwnStartAtRest) {
  const CourseFlightMatch f = straightFlight();
  EXPECT_TRUE(CourseFlightReference::fits(f, test::stateAt({0.2f, 0, 5})));
  EXPECT_FALSE(CourseFlightReference::fits(f, test::stateAt({1, 0, 5})));
  core::State moving = test::stateAt({0, 0, 5});
  moving.velocity = {1, 0, 0};
  EXPECT_FALSE(CourseFlightReference::fits(f, moving));
  EXPECT_FALSE(CourseFlightReference::fits(CourseFlightMatch{}, test::stateAt({0, 0, 5})));
}

TEST(CourseFlightReference, RefusesAFlightItCannotFly) {
  int calls = 0, first = -1;
  const RecordingFallback fallback{&calls, &first};
  EXPECT_THROW(CourseFlightReference(CourseFlightMatch{}, kWaypoints, 1.0f, fallback), std::invalid_argument);
  EXPECT_THROW(CourseFlightReference(straightFlight(), kWaypoints, 0.0f, fallback), std::invalid_argument);
  EXPECT_THROW(CourseFlightReference(straightFlight(), kWaypoints, 1.0f, nullptr), std::invalid_argument);
  EXPECT_THROW(CourseFlightReference(straightFlight(), {{2, 0, 5}}, 1.0f, fallback), std::invalid_argument);
}

}  // namespace
}  // namespace mppi
