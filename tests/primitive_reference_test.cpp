// The primitive reference against a fake PrimitiveSource: which primitive is tracked when, the
// Eq. 4.9 target, the clock and its leash, the fallbacks, and the stored inputs.
#include "server/mppi/primitive_waypoint_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

using core::Vec3;

/// Straight-line "primitives" at 4 m/s from w1 through w2 to w3, 10 ms apart, each with an id
/// that names its triplet's first waypoint (100 + index), and a thrust that counts the samples.
class FakeSource final : public PrimitiveSource {
 public:
  explicit FakeSource(std::vector<Vec3> waypoints) : waypoints_(std::move(waypoints)) {}
  std::optional<PrimitiveMatch> find(const std::string& model, Vec3 w1, Vec3 w2, Vec3 w3) const override {
    ++queries;
    if (model != "thesis-sim" || missing.count(w1.x) != 0) return std::nullopt;
    PrimitiveMatch m;
    for (size_t i = 0; i < waypoints_.size(); ++i)
      if (core::norm(waypoints_[i] - w1) < 1e-6f) m.primitive_id = 100 + static_cast<std::int64_t>(i);
    m.time_step_s = 0.01f;
    for (const auto& [a, b] : {std::pair{w1, w2}, std::pair{w2, w3}}) {
      const float len = core::norm(b - a);
      const Vec3 v = (4.0f / len) * (b - a);
      for (float s = 0.0f; s < len; s += 0.04f) {
        core::State x = test::stateAt(a + (s / len) * (b - a));
        x.velocity = v;
        m.states.push_back(x);
        m.controls.push_back({static_cast<float>(m.controls.size()), {}});
      }
    }
    m.states.push_back(test::stateAt(w3));
    m.controls.push_back({static_cast<float>(m.controls.size()), {}});
    m.w2_index = static_cast<int>(std::ceil(core::norm(w2 - w1) / 0.04f));  // first sample of the second line
    m.w3_index = static_cast<int>(m.states.size()) - 1;
    for (size_t j = 1; j < m.states.size(); ++j) m.states[j].position = m.states[j].position + miss;
    return m;
  }
  std::size_t primitiveCount(const std::string& model) const override { return model == "thesis-sim" ? 10 : 0; }

  mutable int queries = 0;
  std::map<float, bool> missing;  ///< w1.x of triplets that find nothing
  Vec3 miss{};                    ///< added to every state after the first: a primitive beside its waypoints

 private:
  std::vector<Vec3> waypoints_;
};

const std::vector<Vec3> kTrack = {{2, 0, 5}, {4, 0, 5}, {4, 2, 5}, {6, 2, 5}, {6, 4, 5}};

core::State at(Vec3 p) { return test::stateAt(p); }

TEST(PrimitiveReference, FirstLegIsLinearAndPullsTowardsThePrimitiveStartingAtTheFirstWaypoint) {
  FakeSource source(kTrack);
  PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  EXPECT_EQ(ref.status().kind, ReferenceStatus::Kind::kFallbackLinear);
  const core::StartStateTarget target = ref.startStateTarget();
  ASSERT_TRUE(target.active);
  EXPECT_NEAR(core::norm(target.state.position - kTrack[0]), 0.0f, 1e-5f);  // x_0^pi at w_0
  EXPECT_NEAR(target.state.velocity.x, 4.0f, 1e-5f);                        // in its velocity
  EXPECT_EQ(ref.inputAhead(0.1f), std::nullopt);  // no stored inputs on a linear stretch
}

TEST(PrimitiveReference, PassingAWaypointHandsOverToItsPrimitiveWhoseClockStartsAtTheDrone) {
  FakeSource source(kTrack);
  PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  ref.holdAtWaypoint(1);  // w_0 passed, 0.2 m after it
  ref.advance(at({2.2f, 0, 5}), 0.01f);
  ASSERT_EQ(ref.status().kind, ReferenceStatus::Kind::kPrimitive);
  EXPECT_EQ(ref.status().primitive_id, 100);
  // The sample nearest the drone is 0.2 m = 5 samples = 50 ms in; the clock starts there (plus dt).
  EXPECT_NEAR(ref.clock(), 0.05f + 0.01f, 1e-4f);  // there, then one period on
  std::vector<core::State> samples(10);
  ref.sample(0.01f, 10, samples.data());
  for (int j = 0; j < 10; ++j)  // time-indexed along the primitive, 4 m/s
    EXPECT_NEAR(samples[j].position.x, 2.0f + 4.0f * (ref.clock() + 0.01f * static_cast<float>(j + 1)), 1e-3f);
  // The Eq. 4.9 target is now the start of the primitive from w_1.
  ASSERT_TRUE(ref.startStateTarget().active);
  EXPECT_NEAR(core::norm(ref.startStateTarget().state.position - kTrack[1]), 0.0f, 1e-5f);
  // Alg. 2 line 17: the stored input at the matching time (thrust counts samples: 10 ms each).
  const auto u = ref.inputAhead(0.2f);
  ASSERT_TRUE(u);
  EXPECT_NEAR(u->thrust, std::round((ref.clock() + 0.2f) / 0.01f), 0.5f);
}

TEST(PrimitiveReference, TheClockRunsAtTheFlightsPaceButNeverLeadsAStoppedDroneByMoreThanTheLeash) {
  FakeSource source(kTrack);
  PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  ref.holdAtWaypoint(1);
  ref.advance(at({2.0f, 0, 5}), 0.01f);
  const float start = ref.clock();
  for (int i = 0; i < 10; ++i) ref.advance(at({2.0f + 0.04f * static_cast<float>(i + 1), 0, 5}), 0.01f);
  EXPECT_NEAR(ref.clock() - start, 0.1f, 1e-4f);  // a drone keeping pace: 10 periods of 10 ms
  for (int i = 0; i < 200; ++i) ref.advance(at({2.4f, 0, 5}), 0.01f);  // the drone stops
  // Leash: the sample nearest the drone (at 0.1 s) plus max_lead / local speed = 1.5 / 4 s.
  EXPECT_NEAR(ref.clock(), 0.1f + 1.5f / 4.0f, 0.011f);
}

TEST(PrimitiveReference, APrimitiveThatMissesItsWaypointsIsBentThroughThemAndWaitsAtTheNextOne) {
  FakeSource source(kTrack);
  source.miss = {0.0f, 0.6f, -0.3f};
  PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  ref.holdAtWaypoint(1);
  ref.advance(at(kTrack[0]), 0.01f);
  ASSERT_EQ(ref.status().kind, ReferenceStatus::Kind::kPrimitive);
  // The drone keeps pace until the sample at w_1 (50 samples in: 2 m at 4 m/s), then stops 1 m
  // short of w_1 without passing it: the clock waits at w_1's sample.
  for (int i = 0; i < 200; ++i) {
    const float x = std::min(2.0f + 4.0f * 0.01f * static_cast<float>(i + 1), 3.0f);
    ref.advance(at({x, 0.0f, 5.0f}), 0.01f);
  }
  EXPECT_NEAR(ref.clock(), 0.5f, 1e-4f);
  std::vector<core::State> samples(40);
  ref.sample(0.01f, 40, samples.data());
  // Bent onto the waypoint: where the clock waits, the reference is at w_1 itself, not 0.67 m off,
  // and at rest (the drone is 1 m away: 0.5 m of lead is left beyond it, which is 0.125 s).
  EXPECT_NEAR(core::norm(samples[39].position - kTrack[1]), 0.0f, 0.5f + 1e-3f);
  EXPECT_NEAR(samples[39].velocity.x, 0.0f, 1e-6f);
  std::vector<core::State> first(1);
  PrimitiveWaypointReference at_hold(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  at_hold.holdAtWaypoint(1);
  at_hold.advance(at(kTrack[0]), 0.01f);
  for (int i = 0; i < 60; ++i) at_hold.advance(at({2.0f + 0.04f * static_cast<float>(i + 1), 0.0f, 5.0f}), 0.01f);
  at_hold.sample(0.0f, 1, first.data());  // the reference at the clock: the hold at w_1
  EXPECT_NEAR(core::norm(first[0].position - kTrack[1]), 0.0f, 1e-4f);
}

TEST(PrimitiveReference, ADroneOnCourseForTheNextWaypointSeesTheSamplesRunOnBeyondIt) {
  FakeSource source(kTrack);
  // The drone at 3 m, 1 m short of w_1 (4, 0, 5), not yet past it; only its velocity differs.
  const auto samplesFor = [&](Vec3 velocity) {
    PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
    ref.holdAtWaypoint(1);
    ref.advance(at(kTrack[0]), 0.01f);
    core::State drone = at({3.0f, 0.0f, 5.0f});
    drone.velocity = velocity;
    for (int i = 0; i < 100; ++i) ref.advance(drone, 0.01f);
    std::vector<core::State> samples(40);  // 0.4 s: short of the primitive's end at w_2 (1 s)
    ref.sample(0.01f, 40, samples.data());
    return samples;
  };
  // Heading straight at w_1 at 4 m/s (there in 0.25 s): the samples run on past w_1 towards
  // w_2 at the primitive's speed instead of stopping 0.5 m beyond it.
  const auto on_course = samplesFor({4.0f, 0.0f, 0.0f});
  EXPECT_GT(on_course.back().position.y, 0.5f);
  EXPECT_NEAR(core::norm(on_course.back().velocity), 4.0f, 1e-3f);
  // Heading 0.5 m beside it (the same speed, aimed off): the samples stop, at rest, so it brakes.
  const auto off_course = samplesFor({4.0f, 2.0f, 0.0f});
  EXPECT_NEAR(core::norm(off_course.back().velocity), 0.0f, 1e-6f);
  EXPECT_LT(core::norm(off_course.back().position - kTrack[1]), 0.5f + 1e-3f);
}

TEST(PrimitiveReference, WithoutANextPrimitiveTheCurrentOneRunsOnToItsThirdWaypointThenLinear) {
  FakeSource source(kTrack);
  PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  for (int passed = 1; passed <= 3; ++passed) {
    ref.holdAtWaypoint(passed);
    ref.advance(at(kTrack[static_cast<size_t>(passed - 1)]), 0.01f);
  }
  // w_2 passed: the primitive (w_2, w_3, w_4) is tracked; no triplet starts at w_3.
  EXPECT_EQ(ref.status().primitive_id, 102);
  EXPECT_FALSE(ref.startStateTarget().active);
  ref.holdAtWaypoint(4);  // w_3 passed: the same primitive still leads to w_4
  ref.advance(at(kTrack[3]), 0.01f);
  EXPECT_EQ(ref.status().kind, ReferenceStatus::Kind::kPrimitive);
  EXPECT_EQ(ref.status().primitive_id, 102);
  ref.holdAtWaypoint(5);  // the last one passed: hold at it on the linear reference
  ref.advance(at(kTrack[4]), 0.01f);
  EXPECT_EQ(ref.status().kind, ReferenceStatus::Kind::kFallbackLinear);
  std::vector<core::State> samples(5);
  ref.sample(0.01f, 5, samples.data());
  EXPECT_NEAR(core::norm(samples[4].position - kTrack[4]), 0.0f, 1e-4f);
}

TEST(PrimitiveReference, WhenAlg6FindsNothingTheDroneFliesTheLinearFallbackFromWhereItIs) {
  FakeSource source(kTrack);
  source.missing[kTrack[1].x] = true;  // nothing for (w_1, w_2, w_3); w_3 shares x with w_2
  source.missing[kTrack[2].x] = true;
  PrimitiveWaypointReference ref(at({0, 0, 5}), kTrack, source, "thesis-sim", 6.0f, 1.5f);
  ref.holdAtWaypoint(1);
  ref.advance(at(kTrack[0]), 0.01f);
  EXPECT_EQ(ref.status().primitive_id, 100);
  ref.holdAtWaypoint(2);  // w_1 passed: nothing starts here, but (w_0, w_1, w_2) still leads to w_2
  ref.advance(at(kTrack[1]), 0.01f);
  EXPECT_EQ(ref.status().primitive_id, 100);
  ref.holdAtWaypoint(3);  // w_2 passed: no primitive leads to w_3 any more
  ref.advance(at({4.1f, 2.0f, 5.0f}), 0.01f);
  EXPECT_EQ(ref.status().kind, ReferenceStatus::Kind::kFallbackLinear);
  std::vector<core::State> samples(20);
  ref.sample(0.01f, 20, samples.data());
  EXPECT_GT(samples[19].position.x, 4.1f);  // from the drone towards w_3 = (6, 2, 5)
  EXPECT_NEAR(samples[19].position.y, 2.0f, 1e-3f);
  EXPECT_GE(ref.missedQueries(), 2);

  FakeSource unknown(kTrack);
  PrimitiveWaypointReference other(at({0, 0, 5}), kTrack, unknown, "mrs-x500", 6.0f, 1.5f);
  EXPECT_FALSE(other.startStateTarget().active);  // no primitives for the model: linear only
  EXPECT_EQ(other.status().kind, ReferenceStatus::Kind::kFallbackLinear);
}

}  // namespace
}  // namespace mppi
