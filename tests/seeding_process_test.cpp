// db::SeedingProcess: a mission's triplets solved in a helper process and stored once; a refused
// request leaves the helper serving; a stopped helper says so instead of hanging, also to a
// caller already waiting on it. Its own test
// executable: the helper is forked, which is only safe while the process has one thread.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "core/drone_model.hpp"
#include "db/primitive_store.hpp"
#include "db/seeding_process.hpp"

namespace mppi {
namespace {

namespace fs = std::filesystem;

class SeedingProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (fs::temp_directory_path() / ("mppi-seeding-" + std::to_string(::getpid()) + ".db")).string();
    fs::remove(path_);
    db::PrimitiveStore store(path_, db::OpenMode::kCreate);
    store.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
    track_.name = "course";
    track_.start = {0, 0, 5};
    track_.waypoints = {{4, 0, 5}, {7, 3, 5}, {5, 7, 6}, {1, 7, 6}};
    params_.solver.nodes_per_segment = 10;  // a quick solve; the server uses the default
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path_ + suffix);
  }
  std::int64_t primitiveRows() {
    db::PrimitiveStore store(path_, db::OpenMode::kReadOnly);
    SQLite::Statement q(store.database(), "SELECT count(*) FROM primitive WHERE solver LIKE '%seeded: track course%'");
    q.executeStep();
    return q.getColumn(0).getInt64();
  }

  std::string path_;
  core::Track track_;
  db::SeedParams params_;
};

TEST_F(SeedingProcessTest, SolvesEachTripletOnceAndStoresItForTheCaller) {
  db::SeedingProcess helper(path_);
  const auto first = helper.seed(track_, params_);
  ASSERT_EQ(first.size(), 2u);
  for (const auto& o : first) {
    EXPECT_TRUE(o.stored) << o.reason;
    EXPECT_FALSE(o.already_there);
    EXPECT_GT(o.primitive_id, 0);
    EXPECT_GT(o.flight_time_s, 0.5);  // 4-5 m legs: no drone flies them in less
  }
  EXPECT_EQ(primitiveRows(), 2);
  const auto again = helper.seed(track_, params_);
  ASSERT_EQ(again.size(), 2u);
  for (size_t k = 0; k < again.size(); ++k) {
    EXPECT_TRUE(again[k].already_there);
    EXPECT_EQ(again[k].primitive_id, first[k].primitive_id);
  }
  EXPECT_EQ(primitiveRows(), 2);
  // The same course under another name is solved again into the flights the file holds: already
  // there (it said "stored", with the old ids).
  core::Track renamed = track_;
  renamed.name = "course-again";
  const auto other = helper.seed(renamed, params_);
  ASSERT_EQ(other.size(), 2u);
  for (size_t k = 0; k < other.size(); ++k) {
    EXPECT_TRUE(other[k].already_there) << other[k].reason;
    EXPECT_FALSE(other[k].stored);
    EXPECT_EQ(other[k].primitive_id, first[k].primitive_id);
  }
}

TEST_F(SeedingProcessTest, NoTripletStartsPastTheMissionsDeadline) {
  // A caller's deadline crosses the pipe to the helper: past it, the triplets are not solved
  // (one mission of bad triplets held the solver 316 s after its caller had left at 5 s).
  db::SeedingProcess helper(path_);
  db::SeedParams late = params_;
  late.deadline_unix_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() - 1.0;
  const auto outcomes = helper.seed(track_, late);
  ASSERT_EQ(outcomes.size(), 2u);
  for (const auto& o : outcomes) {
    EXPECT_FALSE(o.stored);
    EXPECT_EQ(o.reason, "not solved: the mission's time budget was spent");
  }
  EXPECT_EQ(primitiveRows(), 0);
  db::SeedParams spent = params_;
  spent.max_wall_s = 1e-9;  // spent before the first triplet
  EXPECT_FALSE(helper.seed(track_, spent)[0].stored);
  EXPECT_TRUE(helper.seed(track_, params_)[0].stored);  // without a budget: solved
}

TEST_F(SeedingProcessTest, ASolveUnderWayCanBeCancelledAndTheHelperServesOn) {
  // A long course (18 triplets); cancelled once its solve has started.
  core::Track zigzag = track_;
  zigzag.name = "zigzag";
  zigzag.waypoints.clear();
  for (int i = 0; i < 20; ++i)
    zigzag.waypoints.push_back({4.0f * static_cast<float>(i + 1), i % 2 ? 3.0f : 0.0f, 5.0f});
  db::SeedingProcess helper(path_);
  std::atomic<bool> cancelled{false};
  std::thread canceller([&] {
    for (int i = 0; i < 3000 && !cancelled; ++i) {  // until the solve has started (at most 30 s)
      cancelled = helper.cancelSolve();
      if (!cancelled) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  EXPECT_THROW(helper.seed(zigzag, params_), std::runtime_error);
  canceller.join();
  EXPECT_TRUE(cancelled);
  EXPECT_FALSE(helper.cancelSolve());  // nothing under way any more
  const auto after = helper.seed(track_, params_);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_TRUE(after[0].stored) << after[0].reason;
}

TEST_F(SeedingProcessTest, ObstaclesReachTheSolverAndMarkTheCourse) {
  // Triplet 0 solved without obstacles first; then a pillar stands on that flight, a quarter
  // of the way along, and the course is seeded again around it.
  db::SeedingProcess helper(path_);
  const auto without = helper.seed(track_, params_);
  ASSERT_EQ(without.size(), 2u);
  ASSERT_TRUE(without[0].stored) << without[0].reason;
  // The stored states are in the primitive's frame (w1 at the origin, turned about z): back
  // onto the track, in the horizontal plane.
  auto flownOnTrack = [this](std::int64_t id) {
    db::PrimitiveStore store(path_, db::OpenMode::kReadOnly);
    const std::optional<db::Primitive> p = store.get(id);
    std::vector<core::Vec3> on_track;
    if (!p) return on_track;
    const core::Vec3 world_w1 = track_.waypoints[0], world_leg = track_.waypoints[1] - track_.waypoints[0];
    const core::Vec3 frame_leg = p->waypoints[1] - p->waypoints[0];
    const float turn = std::atan2(world_leg.y, world_leg.x) - std::atan2(frame_leg.y, frame_leg.x);
    for (const core::State& x : p->states) {
      const core::Vec3 local = x.position - p->waypoints[0];
      on_track.push_back({world_w1.x + std::cos(turn) * local.x - std::sin(turn) * local.y,
                          world_w1.y + std::sin(turn) * local.x + std::cos(turn) * local.y, 0.0f});
    }
    return on_track;
  };
  const std::vector<core::Vec3> free_flight = flownOnTrack(without[0].primitive_id);
  ASSERT_GT(free_flight.size(), 20u);
  const core::Vec3 axis = free_flight[free_flight.size() / 4];
  const float radius = 0.3f;

  core::Track with_pillar = track_;
  with_pillar.obstacles = {core::Obstacle::cylinder(axis.x, axis.y, radius, 0.0f, 10.0f)};
  const auto around = helper.seed(with_pillar, params_);
  ASSERT_EQ(around.size(), 2u);
  for (const auto& o : around) {
    EXPECT_TRUE(o.stored) << o.reason;
    EXPECT_FALSE(o.already_there) << "the same waypoints around an obstacle are another course";
  }
  EXPECT_EQ(primitiveRows(), 4);
  EXPECT_TRUE(helper.seed(with_pillar, params_)[0].already_there);
  float closest = 1e9f;
  for (const core::Vec3& p : flownOnTrack(around[0].primitive_id))
    closest = std::min(closest, std::hypot(p.x - axis.x, p.y - axis.y));
  // Kept out of at the solver's nodes with the seeding clearance (0.5 m); between them, at
  // 0.01 s, the chord may cut a few centimetres of that, never into the pillar.
  EXPECT_GT(closest, radius + static_cast<float>(params_.obstacle_clearance_m) - 0.1f);
}

TEST_F(SeedingProcessTest, ARefusedRequestLeavesTheHelperServing) {
  db::SeedingProcess helper(path_);
  db::SeedParams unknown = params_;
  unknown.model = "no-such-drone";
  EXPECT_THROW(helper.seed(track_, unknown), std::invalid_argument);
  core::Track short_track = track_;
  short_track.waypoints.resize(2);
  EXPECT_THROW(helper.seed(short_track, params_), std::invalid_argument);
  core::Track line_break = track_;
  line_break.name = "a\nb";
  EXPECT_THROW(helper.seed(line_break, params_), std::invalid_argument);
  EXPECT_EQ(helper.seed(track_, params_).size(), 2u);
}

TEST_F(SeedingProcessTest, AStoppedHelperSaysItIsGone) {
  db::SeedingProcess helper(path_);
  helper.stop();
  EXPECT_THROW(helper.seed(track_, params_), db::SeedingHelperGone);
  EXPECT_THROW(helper.seed(track_, params_), db::SeedingHelperGone);
  EXPECT_EQ(primitiveRows(), 0);
}

TEST_F(SeedingProcessTest, StopWakesACallerWaitingOnASolve) {
  db::SeedingProcess helper(path_);
  core::Track longer = track_;
  for (int i = 0; i < 8; ++i) longer.waypoints.push_back({float(i % 3), float(7 - i % 2), 5.0f + float(i % 2)});
  bool gone = false;
  size_t outcomes = 0;
  std::thread caller([&] {
    try {
      outcomes = helper.seed(longer, params_).size();
    } catch (const db::SeedingHelperGone&) {
      gone = true;
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // most likely mid-solve; either way it ends
  helper.stop();
  caller.join();  // the check: this returns (a blocked read would hang here)
  EXPECT_TRUE(gone || outcomes == longer.waypoints.size() - 2);
  EXPECT_THROW(helper.seed(track_, params_), db::SeedingHelperGone);
}

}  // namespace
}  // namespace mppi
