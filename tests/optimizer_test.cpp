#include <gtest/gtest.h>

#include <sched.h>

#include <atomic>
#include <cmath>
#include <future>
#include <memory>

#include "core/dynamics.hpp"
#include "server/mppi/cpu_rollout_backend.hpp"
#include "server/mppi/mppi_optimizer.hpp"
#include "server/mppi/waypoint_controller.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

/// Flies `steps` control periods towards `target`; `mean_tilt_cos` (if given) receives the mean
/// of the body z axis' vertical component over the last 50 steps.
core::State flyTo(core::Vec3 target, const core::MppiSettings& settings, ThreadPool& pool, int steps,
                  float* mean_tilt_cos = nullptr) {
  const auto model = test::thesisModel();
  WaypointController controller(model, settings, ControlTask{{target}, {}}, std::make_unique<CpuRolloutBackend>(pool));
  core::State x = test::stateAt({0.0f, 0.0f, 5.0f});
  double tilt_sum = 0.0;
  for (int i = 0; i < steps; ++i) {
    x = core::step(model, x, controller.update(x, i * 0.01).command, 0.01f);
    if (i >= steps - 50) tilt_sum += core::bodyZAxis(x.orientation).z;
  }
  if (mean_tilt_cos != nullptr) *mean_tilt_cos = static_cast<float>(tilt_sum / 50.0);
  return x;
}

TEST(MppiOptimizer, BringsTheDroneFromRestToHoverAtAPoint2mAway) {
  ThreadPool pool(2);
  const core::Vec3 target{2.0f, 0.0f, 5.0f};
  float tilt = 0.0f;
  const core::State x = flyTo(target, core::MppiSettings{}, pool, 500, &tilt);  // 5 s
  EXPECT_LT(core::norm(x.position - target), 0.15f);
  EXPECT_LT(core::norm(x.velocity), 0.3f);
  // Level on average: the sampled hover jitters by a few degrees from step to step (the last
  // state alone ranged 0.95-1.0 over seeds 1-6, the 0.5 s mean 0.979-0.995).
  EXPECT_GT(tilt, 0.98f);
}

TEST(MppiOptimizer, SameSeedSameFlightWhateverTheThreadCount) {
  ThreadPool one(1), two(2);
  core::MppiSettings s;
  s.rollouts = 128;
  const core::State a = flyTo({1.0f, 1.0f, 5.0f}, s, one, 60);
  const core::State b = flyTo({1.0f, 1.0f, 5.0f}, s, two, 60);
  EXPECT_EQ(a.position.x, b.position.x);
  EXPECT_EQ(a.position.y, b.position.y);
  EXPECT_EQ(a.velocity.z, b.velocity.z);
  s.seed = 2;
  const core::State c = flyTo({1.0f, 1.0f, 5.0f}, s, two, 60);
  EXPECT_NE(a.position.x, c.position.x);
}

TEST(MppiOptimizer, UpdatedNominalStaysWithinLimits) {
  ThreadPool pool(2);
  const auto model = test::thesisModel();
  core::MppiSettings s;
  s.noise_variance = {400.0f, {400.0f, 400.0f, 400.0f}};  // noise far beyond every limit
  s.lambda = 1e3f;                                        // average many rollouts
  CpuRolloutBackend backend(pool);
  MppiOptimizer opt(model, s, backend);
  std::vector<core::State> ref(static_cast<size_t>(s.horizon_steps), test::stateAt({3.0f, 0.0f, 0.0f}));
  for (int it = 0; it < 5; ++it) {
    opt.iterate(test::stateAt({}), ref.data(), {}, 0, {});
    for (const auto& u : opt.nominal()) {
      EXPECT_GE(u.thrust, model.thrust_min);
      EXPECT_LE(u.thrust, model.thrust_max);
      EXPECT_LE(std::abs(u.body_rate.x), model.rate_xy_max);
      EXPECT_LE(std::abs(u.body_rate.z), model.rate_z_max);
    }
  }
}

TEST(MppiOptimizer, FractionalShiftInterpolatesTheNominal) {
  // control period half the prediction step: after an iteration the sequence moves half a step.
  ThreadPool pool(1);
  const auto model = test::thesisModel();
  core::MppiSettings s;
  s.rollouts = 1;  // only the noise-free nominal: the update keeps the sequence
  s.horizon_steps = 4;
  s.step_s = 0.02f;
  s.control_period_s = 0.01f;
  CpuRolloutBackend backend(pool);
  MppiOptimizer opt(model, s, backend);
  std::vector<core::State> ref(4);
  opt.iterate(test::stateAt({}), ref.data(), {}, 0, {});
  for (const auto& u : opt.nominal()) EXPECT_NEAR(u.thrust, model.hover_thrust, 1e-5f);
}

/// A backend whose first `failures` updates come back NaN (a poisoned plan).
class PoisonedBackend final : public RolloutBackend {
 public:
  explicit PoisonedBackend(int failures) : failures_(failures) {}
  std::string name() const override { return "poisoned"; }
  IterationStats improve(const core::RolloutProblem& p, core::Control* updated_nominal) override {
    const bool poison = calls_++ < failures_;
    for (int j = 0; j < p.horizon_steps; ++j)
      updated_nominal[j] = poison ? core::Control{NAN, {0.0f, NAN, 0.0f}} : p.nominal[j];
    return {};
  }
  int calls() const { return calls_; }

 private:
  int failures_;
  int calls_ = 0;
};

TEST(MppiOptimizer, ANonFinitePlanIsSolvedAgainFromHoverAndNeverEmitted) {
  const auto model = test::thesisModel();
  core::MppiSettings s;
  s.horizon_steps = 5;
  std::vector<core::State> ref(5);
  PoisonedBackend once(1);
  MppiOptimizer opt(model, s, once);
  const auto out = opt.iterate(test::stateAt({}), ref.data(), {}, 0, {});
  EXPECT_EQ(once.calls(), 2);
  EXPECT_EQ(opt.recoveries(), 1u);
  EXPECT_FLOAT_EQ(out.command.thrust, model.hover_thrust);  // from the hover plan
  for (const auto& u : opt.nominal()) EXPECT_TRUE(std::isfinite(u.thrust) && std::isfinite(u.body_rate.y));

  PoisonedBackend always(1000);
  MppiOptimizer stuck(model, s, always);
  EXPECT_THROW(stuck.iterate(test::stateAt({}), ref.data(), {}, 0, {}), NonFinitePlan);
}

/// K=64 rollouts hovering at the origin around a hover plan, the reference standing 1 m off.
struct HoverProblem {
  explicit HoverProblem(const core::DroneModel& model) {
    s.rollouts = 64;
    nominal.assign(static_cast<size_t>(s.horizon_steps), core::hoverControl(model));
    ref.assign(static_cast<size_t>(s.horizon_steps), test::stateAt({1.0f, 0.0f, 0.0f}));
    out.resize(nominal.size());
    p.model = model;
    p.weights = s.costs;
    p.initial_state = test::stateAt({});
    p.previous_control = core::hoverControl(model);
    p.nominal = nominal.data();
    p.reference = ref.data();
    p.horizon_steps = s.horizon_steps;
    p.dt = s.step_s;
    p.noise_std = {2.0f, {1.0f, 1.0f, 1.0f}};
    p.noise_key = core::noiseKey(3, 0);
    p.rollouts = s.rollouts;
    p.lambda = s.lambda;
  }
  core::MppiSettings s;
  std::vector<core::Control> nominal, out;
  std::vector<core::State> ref;
  core::RolloutProblem p;
};

TEST(CpuRolloutBackend, NominalRolloutHasNoNoiseAndCostsMatchADirectRollout) {
  ThreadPool pool(2);
  const auto model = test::thesisModel();
  CpuRolloutBackend backend(pool);
  HoverProblem hover(model);
  const core::MppiSettings& s = hover.s;
  const core::RolloutProblem& p = hover.p;
  std::vector<core::Control>& out = hover.out;
  backend.improve(p, out.data());
  // Rollout 0 hovers in place: its cost is the tracking cost of standing 1 m off the reference.
  EXPECT_NEAR(backend.lastCosts()[0], static_cast<float>(s.horizon_steps) * s.costs.tracking.position, 1e-2f);
  for (int k : {1, 17, 63})
    EXPECT_FLOAT_EQ(backend.lastCosts()[k], core::rollout(p, static_cast<std::uint32_t>(k), nullptr));
}

TEST(ThreadPool, ParallelForCoversEveryIndexOnceFromConcurrentCallers) {
  ThreadPool pool(3);
  std::vector<std::atomic<int>> hits(1000);
  auto work = [&] {
    pool.parallelFor(1000, 7, [&](int b, int e) {
      for (int i = b; i < e; ++i) hits[i].fetch_add(1);
    });
  };
  std::thread t1(work), t2(work);
  work();
  t1.join();
  t2.join();
  for (const auto& h : hits) EXPECT_EQ(h.load(), 3);
}

TEST(ThreadPool, BackgroundWorkersRunUnderSchedIdleAndOthersUnderTheDefault) {
  ThreadPool background(2, true), normal(2);
  std::atomic<int> background_policy{-1}, normal_policy{-1};
  std::promise<void> ran_background, ran_normal;
  background.post([&] {
    background_policy = sched_getscheduler(0);
    ran_background.set_value();
  });
  normal.post([&] {
    normal_policy = sched_getscheduler(0);
    ran_normal.set_value();
  });
  ran_background.get_future().wait();
  ran_normal.get_future().wait();
  EXPECT_EQ(background_policy.load(), SCHED_IDLE);
  EXPECT_EQ(normal_policy.load(), SCHED_OTHER);
}

TEST(CpuRolloutBackend, ACancelledSolveThrowsInsteadOfReturningAPlan) {
  ThreadPool pool(2);
  std::atomic<bool> cancel{false};
  CpuRolloutBackend backend(pool, &cancel);
  HoverProblem hover(test::thesisModel());
  EXPECT_NO_THROW(backend.improve(hover.p, hover.out.data()));
  cancel = true;
  EXPECT_THROW(backend.improve(hover.p, hover.out.data()), SolveCancelled);
}

}  // namespace
}  // namespace mppi

namespace mppi {
namespace {

// A task change mid-flight (SessionUpdate) keeps the warm plan and the passed waypoints, and the
// reference is rebuilt from where the drone is towards the new waypoint.
TEST(WaypointController, ChangingTheTaskKeepsThePlanAndStartsTheReferenceAtTheDrone) {
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  core::MppiSettings settings;
  settings.rollouts = 128;
  settings.reference = core::ReferenceKind::kLinear;
  ThreadPool pool(2);
  WaypointController controller(model, settings, ControlTask{{{0.3f, 0.0f, 5.0f}, {10.0f, 0.0f, 5.0f}}, {}},
                                std::make_unique<CpuRolloutBackend>(pool));
  core::State x;
  x.position = {0.0f, 0.0f, 5.0f};
  ControlStep step = controller.update(x, 0.0);
  ASSERT_EQ(step.waypoints_passed, 1);  // within d_w of the first at once
  step = controller.update(x, 0.01);
  const std::vector<core::Control> warm = controller.optimizer().nominal();
  controller.changeTask(std::vector<core::Vec3>{{0.0f, 4.0f, 5.0f}}, std::vector<core::Obstacle>{}, 2.0f);
  const std::vector<core::Control>& after = controller.optimizer().nominal();
  ASSERT_EQ(after.size(), warm.size());
  for (size_t j = 0; j < warm.size(); ++j) {  // nothing re-initialised
    EXPECT_EQ(after[j].thrust, warm[j].thrust) << j;
    EXPECT_EQ(after[j].body_rate.y, warm[j].body_rate.y) << j;
  }
  EXPECT_EQ(controller.waypointsPassed(), 1);
  ASSERT_EQ(controller.task().waypoints.size(), 2u);
  EXPECT_EQ(controller.task().waypoints[1].y, 4.0f);
  EXPECT_FLOAT_EQ(controller.optimizer().settings().reference_speed_m_s, 2.0f);
  step = controller.update(x, 0.02);
  EXPECT_EQ(step.next_waypoint, 1);
  // The first reference sample heads from the drone to (0, 4, 5), not along the old leg to x = 10.
  const core::Vec3 ahead = controller.reference()[0].position;
  EXPECT_GT(ahead.y, 0.0f);
  EXPECT_NEAR(ahead.x, 0.0f, 1e-3f);
}

// The server counts a waypoint passed only clearly inside d_w (core::kControllerPassMargin): at the edge
// the state it sees may be off by the estimate's noise, and a waypoint it counted too early was
// never flown again while the true drone had missed it.
TEST(WaypointController, AWaypointAtTheEdgeOfItsNeighbourhoodIsNotCountedYet) {
  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  core::MppiSettings settings;
  settings.rollouts = 64;
  settings.reference = core::ReferenceKind::kLinear;
  const float d_w = settings.costs.waypoint.radius_m;
  ThreadPool pool(2);
  WaypointController controller(model, settings, ControlTask{{{5.0f, 0.0f, 5.0f}, {10.0f, 0.0f, 5.0f}}, {}},
                                std::make_unique<CpuRolloutBackend>(pool));
  core::State x;
  x.position = {5.0f - 0.995f * d_w, 0.0f, 5.0f};  // inside d_w, within the margin of its edge
  EXPECT_EQ(controller.update(x, 0.0).waypoints_passed, 0);
  x.position = {5.0f - core::controllerPassRadius(d_w) + 1e-4f, 0.0f, 5.0f};
  EXPECT_EQ(controller.update(x, 0.01).waypoints_passed, 1);
  EXPECT_LT(core::controllerPassRadius(d_w), d_w);
  EXPECT_GT(core::controllerPassRadius(d_w), 0.95f * d_w);
}

}  // namespace
}  // namespace mppi
