// mppi-experiment's parts: variants, the report's arithmetic, and a small experiment flown
// through a loopback server (lockstep, CPU backend).
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "sim_client/experiment.hpp"
#include "tests/support/control_service_harness.hpp"

namespace mppi {
namespace {

TEST(ExperimentVariants, TheThesisVariantsChangeWhatTheirTablesSay) {
  const auto v = sim::selectVariants("linear,primitive,primitive-position,primitive-repeat-last");
  ASSERT_EQ(v.size(), 4u);
  core::MppiSettings s;
  v[2].apply(s);  // Table 5.4: position only
  EXPECT_EQ(s.reference, core::ReferenceKind::kPrimitive);
  EXPECT_EQ(s.costs.primitive.velocity, 0.0f);
  EXPECT_EQ(s.costs.primitive.orientation, 0.0f);
  EXPECT_GT(s.costs.primitive.position, 0.0f);
  core::MppiSettings r;
  v[3].apply(r);  // Table 5.5: no database inputs
  EXPECT_EQ(r.input_init, core::InputInit::kRepeatLast);
  EXPECT_THROW(sim::selectVariants("linear,fastest"), std::invalid_argument);
  EXPECT_THROW(sim::selectVariants(""), std::invalid_argument);
}

TEST(ExperimentReport, RatiosAndComparisonsComeFromTheRuns) {
  sim::ExperimentPlan plan;
  core::Track free_track, obstacle_track;
  free_track.name = "free";
  obstacle_track.name = "pillar";
  obstacle_track.obstacles = {core::Obstacle::cylinder(0, 0, 1)};
  plan.tracks = {free_track, obstacle_track};
  plan.variants = sim::selectVariants("linear,primitive");
  auto record = [](int track, int variant, int run, double time, bool success, int collisions) {
    sim::RunRecord r{track, variant, run, true, {}, {}};
    r.result.time_s = time;
    r.result.success = success;
    r.result.collisions = collisions;
    r.result.waypoints_total = 4;
    r.result.waypoints_passed = success ? 4 : 3;
    return r;
  };
  // free: linear 8 and 8 s, primitive 6 and 7 s; time-optimal 5 s. pillar: one collision.
  const std::vector<sim::RunRecord> records = {record(0, 0, 0, 8.0, true, 0), record(0, 0, 1, 8.0, true, 0),
                                               record(0, 1, 0, 6.0, true, 0), record(0, 1, 1, 7.0, false, 0),
                                               record(1, 0, 0, 3.0, true, 0), record(1, 1, 0, 3.0, false, 1)};
  const std::vector<sim::TimeOptimal> optimal = {{5.0, "solved"}, {2.0, "solved"}};
  const std::string md = sim::experimentMarkdown(plan, records, optimal);
  EXPECT_NE(md.find("| free | linear | 2 | 100 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 5.000 | 1.60 |"), std::string::npos) << md;                             // linear 8 / 5
  EXPECT_NE(md.find("| 5.000 | 1.30 |"), std::string::npos) << md;                             // primitive 6.5 / 5
  EXPECT_NE(md.find("| primitive | 50.0 | 50 | 1.30x | -18.8 % |"), std::string::npos) << md;  // 6.5 / 8
  EXPECT_NE(md.find("| 2.000 | 1.50 |"), std::string::npos) << md;                             // pillar 3 / 2
  EXPECT_NE(md.find("| primitive | 0.0 | 1 | 75.0 | 1.50x |"), std::string::npos) << md;       // the obstacle summary
  const std::string unsolved =
      sim::experimentMarkdown(plan, records, {{5.0, "solved"}, {std::nullopt, "n/a (no convergence)"}});
  EXPECT_NE(unsolved.find("n/a (no convergence) | - |"), std::string::npos) << unsolved;
  EXPECT_NE(unsolved.find("| primitive | 0.0 | 1 | 75.0 | - |"), std::string::npos) << unsolved;
  const std::string csv = sim::experimentRunsCsv(plan, records);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);  // header + 6 runs
}

TEST(Experiment, FliesEveryTrackVariantAndRunAsParallelSessions) {
  test::ControlServiceHarness harness;
  sim::ExperimentPlan plan;
  core::Track track;
  track.name = "short";
  track.start = {0, 0, 5};
  track.waypoints = {{2, 0, 5}, {4, 1, 5}};
  track.bounds = core::boundsAround(track, 10.0f);
  plan.tracks = {track};
  // The primitive variant flies the fallback here (no database): it must still run and pass.
  plan.variants = sim::selectVariants("linear,primitive");
  plan.runs = 2;
  plan.parallel = 3;
  plan.base.settings.rollouts = 128;
  plan.base.overrides = {"rollouts"};
  plan.base.record_path = true;
  int last_done = 0, calls = 0;
  const auto records = sim::runExperiment(harness.channel, plan, [&](int done, int total) {
    EXPECT_EQ(total, 4);
    EXPECT_GT(done, last_done);
    last_done = done;
    ++calls;
  });
  EXPECT_EQ(calls, 4);
  ASSERT_EQ(records.size(), 4u);
  for (const auto& r : records) {
    EXPECT_TRUE(r.ran) << r.error;
    EXPECT_TRUE(r.result.success) << r.result.waypoints_passed;
    EXPECT_FALSE(r.result.path.empty());
  }
  EXPECT_EQ(records[2].variant, 1);  // plan order: track, variant, run
  const std::string paths = sim::experimentPathsCsv(plan, records, 5);
  EXPECT_NE(paths.find("short,primitive,1,"), std::string::npos);
}

}  // namespace
}  // namespace mppi
