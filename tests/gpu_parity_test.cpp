// CPU vs CUDA backend parity, batching, and a flight on the GPU. Every test skips with a message
// when no usable CUDA device is present (CI has none); run them on a GPU machine.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <fstream>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "server/mppi/cpu_rollout_backend.hpp"
#include "server/mppi/cuda_batch_runner.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/control_service.hpp"
#include "server/service/live_primitive_source.hpp"
#include "sim_client/flight_runner.hpp"
#include "tests/support/hand_flight.hpp"
#include "tests/support/loopback_server.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

#define SKIP_WITHOUT_GPU()                                               \
  do {                                                                   \
    const CudaDeviceInfo info = probeCudaDevice();                       \
    if (!info.available) GTEST_SKIP() << "no GPU: " << info.description; \
  } while (0)

/// A random but flyable problem: its own arrays, so the RolloutProblem's pointers stay valid.
struct RandomProblem {
  std::vector<core::Control> nominal;
  std::vector<core::State> reference;
  std::vector<core::Vec3> waypoints;
  std::vector<core::Obstacle> obstacles;
  core::RolloutProblem problem;

  /// `primitive`: the terms of the primitive reference too (c^pi tracking weights, Eq. 4.9 target).
  RandomProblem(std::mt19937& rng, int horizon, const core::DroneModel& model, bool primitive = false) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    problem.model = model;
    problem.horizon_steps = horizon;
    problem.dt = 0.01f;
    problem.noise_std = {2.0f, {1.87f, 1.87f, 1.22f}};
    problem.noise_key = core::noiseKey(rng(), rng());
    core::State x;
    x.position = {3.0f * u(rng), 3.0f * u(rng), 5.0f + u(rng)};
    x.orientation = core::normalized(core::Quat{1.0f, 0.2f * u(rng), 0.2f * u(rng), 0.3f * u(rng)});
    x.velocity = {3.0f * u(rng), 3.0f * u(rng), u(rng)};
    x.body_rate = {u(rng), u(rng), 0.2f * u(rng)};
    problem.initial_state = x;
    problem.previous_control = {model.hover_thrust + 2.0f * u(rng), {u(rng), u(rng), 0.1f * u(rng)}};
    for (int j = 0; j < horizon; ++j) {
      nominal.push_back(core::clampToLimits(
          model, {model.hover_thrust + 4.0f * u(rng), {3.0f * u(rng), 3.0f * u(rng), 0.3f * u(rng)}}));
      core::State r;
      r.position = x.position + core::Vec3{0.05f * static_cast<float>(j), 0.5f * u(rng), 0.0f};
      r.velocity = {5.0f, 0.0f, 0.0f};
      reference.push_back(r);
    }
    waypoints = {x.position + core::Vec3{0.4f, 0.0f, 0.0f}, x.position + core::Vec3{1.0f, 0.3f, 0.0f}};
    // One obstacle of every shape where the rollouts go, so each shape's test decides costs.
    obstacles = {
        core::Obstacle::cylinder(x.position.x + 0.8f, x.position.y + 0.6f, 0.5f, 0.0f, 20.0f),
        core::Obstacle::sphere(x.position + core::Vec3{0.6f, -0.5f, 0.1f}, 0.35f),
        core::Obstacle::box(x.position + core::Vec3{0.3f, -0.2f, -0.6f}, x.position + core::Vec3{0.9f, 0.2f, -0.2f})};
    problem.nominal = nominal.data();
    problem.reference = reference.data();
    problem.waypoints = waypoints.data();
    problem.waypoint_count = static_cast<int>(waypoints.size());
    problem.obstacles = obstacles.data();
    problem.obstacle_count = static_cast<int>(obstacles.size());
    if (primitive) {
      problem.weights.tracking = problem.weights.primitive;
      problem.start_target.active = true;
      problem.start_target.state.position = x.position + core::Vec3{0.6f + 0.2f * u(rng), 0.2f * u(rng), 0.1f};
      problem.start_target.state.velocity = {4.0f, u(rng), 0.0f};
      problem.start_target.state.orientation = core::normalized(core::Quat{1.0f, 0.0f, -0.2f, 0.0f});
    } else {
      problem.weights.waypoint.distance_weight = 100.0f;  // c_p^w (thesis 5.3), as the x500 flies
    }
  }
};

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// |a - b| relative to the cost's magnitude, at least `scale` (the size of its terms), as costs
/// pass through zero.
float costError(float a, float b, float scale) { return std::abs(a - b) / std::max(scale, std::abs(b)); }

/// ||a - b|| / ||b|| over all rollouts (tools METHOD: norm-wise, so that a cost near zero after
/// the -10000 waypoint reward cancels its terms does not stand for the whole vector).
double normRelativeError(const std::vector<float>& a, const std::vector<float>& b) {
  double diff = 0.0, ref = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff += (static_cast<double>(a[i]) - b[i]) * (static_cast<double>(a[i]) - b[i]);
    ref += static_cast<double>(b[i]) * b[i];
  }
  return std::sqrt(diff / ref);
}

/// How two runs' costs differ bit for bit: how many, and the first (its index and both values,
/// in hex too) for the failure message.
struct CostMismatches {
  int count = 0;
  std::string first;
};
CostMismatches costMismatches(const std::vector<float>& got, const std::vector<float>& expected) {
  CostMismatches m;
  if (got.size() != expected.size())
    return {1, "sizes differ: " + std::to_string(got.size()) + " against " + std::to_string(expected.size())};
  for (size_t k = 0; k < got.size(); ++k) {
    if (got[k] == expected[k]) continue;
    if (m.count++ > 0) continue;
    std::ostringstream first;
    first << "first rollout " << k << ": " << got[k] << " against " << expected[k] << std::hexfloat << " (" << got[k]
          << " against " << expected[k] << ")";
    m.first = first.str();
  }
  return m;
}

/// The seed of a test's random problems: MPPI_TEST_SEED when set (to repeat a failure), else a
/// fresh one. Every test traces it, so a failure names the seed that repeats it.
unsigned testSeed() {
  if (const char* given = std::getenv("MPPI_TEST_SEED")) return static_cast<unsigned>(std::strtoul(given, nullptr, 10));
  return std::random_device{}();
}

/// Every kernel configuration the server offers (--cuda-block-threads, --cuda-input).
std::vector<std::pair<std::string, CudaTuning>> kernelConfigurations() {
  return {{"128 threads, inputs inline", {128, CudaInputPath::kAuto}},
          {"64 threads", {64, CudaInputPath::kAuto}},
          {"32 threads", {32, CudaInputPath::kAuto}},
          {"inputs copied", {128, CudaInputPath::kCopy}},
          {"inputs mapped", {128, CudaInputPath::kMapped}},
          {"inputs regenerated", {128, CudaInputPath::kAuto, false}},
          {"one rollout a thread (not split)", {128, CudaInputPath::kAuto, true, 0, false}},
          {"64 threads, inputs copied", {64, CudaInputPath::kCopy}},
          {"64 threads, inputs mapped", {64, CudaInputPath::kMapped}}};
}

TEST(GpuParity, RolloutCostsAndUpdatedNominalMatchTheCpuBackend) {
  SKIP_WITHOUT_GPU();
  const unsigned seed = testSeed();  // printed below for reproduction
  std::mt19937 rng(seed);
  const auto model = test::thesisModel();
  ThreadPool pool(4);
  CpuRolloutBackend cpu(pool);
  for (const auto& [label, tuning] : kernelConfigurations()) {  // every configuration computes the same
    SCOPED_TRACE(label);
    CudaBatchRunner gpu(tuning);
    for (const auto& [rollouts, horizon] : {std::pair{512, 20}, std::pair{1000, 33}, std::pair{4096, 40}}) {
      for (const auto& [lambda, primitive] :
           {std::pair{1e-5f, false}, std::pair{100.0f, false}, std::pair{1e-5f, true}, std::pair{100.0f, true}}) {
        SCOPED_TRACE(primitive ? "primitive terms" : "linear terms");
        RandomProblem rp(rng, horizon, model, primitive);
        std::vector<core::Control> cpu_nominal(horizon), gpu_nominal(horizon, core::Control{kNaN, {kNaN, kNaN, kNaN}});
        std::vector<float> gpu_costs(rollouts, kNaN);
        rp.problem.rollouts = rollouts;
        rp.problem.lambda = lambda;
        const IterationStats cpu_stats = cpu.improve(rp.problem, cpu_nominal.data());
        IterationStats stats;
        stats.weights.min_cost = kNaN;
        BatchItem item{&rp.problem, gpu_nominal.data(), &stats, gpu_costs.data()};
        gpu.run(&item, 1);
        // Every cost written and close: norm-wise within 1e-4, and each one within 1e-4 of the
        // scale of its terms. A cost is a float sum of terms up to the 10000 waypoint reward, so one
        // that lands near zero keeps the absolute rounding of those terms: on the CPU alone, inputs
        // perturbed by 1e-7 moved such costs by up to 1.7e-4 of their own value. The obstacle and
        // waypoint terms are indicators: a rollout that grazes a boundary within rounding may count
        // it on one side and not the other, a difference of whole multiples of c_obs / c_w. Such
        // flips are allowed for one rollout in a thousand and left out of the comparison.
        const std::vector<float> cpu_costs(cpu.lastCosts().begin(), cpu.lastCosts().begin() + rollouts);
        const float term_scale = rp.problem.weights.waypoint.reward;
        const float indicator = rp.problem.weights.obstacle.collision_cost;
        ASSERT_EQ(indicator, term_scale);  // one quantum for both indicator terms
        std::vector<float> kept_gpu, kept_cpu;
        int flips = 0, not_a_number = 0;  // NaN: an unwritten (poisoned) cost, or one side diverged
        float worst = 0.0f;
        for (int k = 0; k < rollouts; ++k) {
          const float diff = gpu_costs[k] == cpu_costs[k] ? 0.0f : std::abs(gpu_costs[k] - cpu_costs[k]);  // inf == inf
          if (std::isnan(diff)) {
            ++not_a_number;
            continue;
          }
          const float scale = std::max(term_scale, std::abs(cpu_costs[k]));
          const float quanta = std::round(diff / indicator);
          if (diff > 1e-4f * scale && quanta >= 1.0f && std::abs(diff - quanta * indicator) <= 1e-4f * scale) {
            ++flips;
            continue;
          }
          worst = std::max(worst, diff / scale);
          kept_gpu.push_back(gpu_costs[k]);
          kept_cpu.push_back(cpu_costs[k]);
        }
        EXPECT_EQ(not_a_number, 0) << "K=" << rollouts << " N=" << horizon << " seed " << seed;
        EXPECT_LE(flips, std::max(1, rollouts / 1000)) << "K=" << rollouts << " N=" << horizon << " seed " << seed;
        EXPECT_LT(normRelativeError(kept_gpu, kept_cpu), 1e-4)
            << "K=" << rollouts << " N=" << horizon << " seed " << seed;
        EXPECT_LT(worst, 1e-4f) << "K=" << rollouts << " N=" << horizon << " seed " << seed;
        EXPECT_TRUE(std::isfinite(stats.weights.min_cost));
        // The minimum and the nominal's cost are costs like the others, held to the same scale:
        // relative to itself alone, a nominal cost was 1.19e-4 off (MPPI_TEST_SEED=378126625,
        // inputs copied, linear terms, on an H200 with the kernel that ships, 2026-12-21).
        EXPECT_LT(costError(stats.weights.min_cost, cpu_stats.weights.min_cost, term_scale), 1e-4f) << "seed " << seed;
        EXPECT_LT(costError(stats.nominal_cost, cpu.lastCosts()[0], term_scale), 1e-4f) << "seed " << seed;
        // With lambda -> 0 the update is the best rollout's inputs; both must pick the same one
        // unless two costs tie within the float error.
        const auto& c = cpu.lastCosts();
        std::vector<float> sorted(c.begin(), c.end());
        std::sort(sorted.begin(), sorted.end());
        const bool clear_best = sorted[1] - sorted[0] > 1e-3f * std::max(1.0f, std::abs(sorted[0]));
        if (clear_best) {
          EXPECT_EQ(stats.weights.best_rollout, cpu_stats.weights.best_rollout) << "seed " << seed;
        }
        if (lambda > 1.0f) {  // many rollouts share the weight: the sample counts must agree
          EXPECT_NEAR(stats.weights.effective_samples, cpu_stats.weights.effective_samples,
                      1e-3f * cpu_stats.weights.effective_samples)
              << "seed " << seed;
        }
        if (lambda > 1.0f || clear_best) {
          for (int j = 0; j < horizon; ++j) {
            const core::Control a = gpu_nominal[j], b = cpu_nominal[j];
            EXPECT_NEAR(a.thrust, b.thrust, 1e-3f * (1.0f + std::abs(b.thrust))) << "j=" << j << " seed " << seed;
            EXPECT_NEAR(a.body_rate.x, b.body_rate.x, 1e-3f * (1.0f + std::abs(b.body_rate.x))) << "j=" << j;
            EXPECT_NEAR(a.body_rate.y, b.body_rate.y, 1e-3f * (1.0f + std::abs(b.body_rate.y))) << "j=" << j;
            EXPECT_NEAR(a.body_rate.z, b.body_rate.z, 1e-3f * (1.0f + std::abs(b.body_rate.z))) << "j=" << j;
          }
        }
      }
    }
  }
}

TEST(GpuParity, BatchedSessionsWithDifferentKAndNGetWhatTheyGetAlone) {
  SKIP_WITHOUT_GPU();
  const unsigned seed = testSeed();
  SCOPED_TRACE(testing::Message() << "MPPI_TEST_SEED=" << seed);
  std::mt19937 rng(seed);
  for (const auto& [label, tuning] : kernelConfigurations()) {
    SCOPED_TRACE(label);
    CudaBatchRunner gpu(tuning);
    const std::vector<std::pair<int, int>> shapes{{128, 10}, {512, 20}, {2048, 40}, {300, 17}};
    std::vector<RandomProblem> problems;
    for (size_t i = 0; i < shapes.size(); ++i)
      problems.emplace_back(rng, shapes[i].second, i % 2 ? test::x500Model() : test::thesisModel(), i >= 2);
    std::vector<std::vector<core::Control>> alone(shapes.size()), together(shapes.size());
    std::vector<std::vector<float>> alone_costs(shapes.size()), together_costs(shapes.size());
    std::vector<IterationStats> stats(shapes.size());
    std::vector<BatchItem> batch;
    std::vector<std::string> alone_paths;
    const auto pathOf = [](const BatchTiming& t) {
      return std::string(t.split ? "split " : "one ") + (t.inline_input ? "inline"
                                                         : t.copy_input ? "copied"
                                                                        : "mapped");
    };
    for (size_t i = 0; i < shapes.size(); ++i) {
      const auto [k, n] = shapes[i];
      alone[i].assign(n, core::Control{kNaN, {}});
      together[i].assign(n, core::Control{kNaN, {}});
      alone_costs[i].assign(k, kNaN);
      together_costs[i].assign(k, kNaN);
      problems[i].problem.rollouts = k;
      problems[i].problem.lambda = 1e-3f;
      BatchItem single{&problems[i].problem, alone[i].data(), &stats[i], alone_costs[i].data()};
      gpu.run(&single, 1);
      alone_paths.push_back(pathOf(gpu.lastTiming()));
      batch.push_back({&problems[i].problem, together[i].data(), &stats[i], together_costs[i].data()});
    }
    gpu.run(batch.data(), static_cast<int>(batch.size()));
    const std::string together_path = pathOf(gpu.lastTiming());
    for (size_t i = 0; i < shapes.size(); ++i) {
      const CostMismatches m = costMismatches(together_costs[i], alone_costs[i]);
      EXPECT_EQ(m.count, 0) << "session " << i << ", together against alone, " << m.first << "; alone "
                            << alone_paths[i] << ", together " << together_path;
      for (int j = 0; j < shapes[i].second; ++j) {
        EXPECT_EQ(alone[i][j].thrust, together[i][j].thrust) << "session " << i << " j " << j;
        EXPECT_EQ(alone[i][j].body_rate.y, together[i][j].body_rate.y);
      }
    }
  }
}

TEST(GpuParity, StoredAndRegeneratedInputsGiveTheSameBits) {
  SKIP_WITHOUT_GPU();
  const unsigned seed = testSeed();
  SCOPED_TRACE(testing::Message() << "MPPI_TEST_SEED=" << seed);
  std::mt19937 rng(seed);
  const auto model = test::thesisModel();
  CudaBatchRunner stored({128, CudaInputPath::kAuto, true}), regenerated({128, CudaInputPath::kAuto, false});
  // N = 200 at 128 threads needs 410 KB of rows: more than a block has, so that shape
  // regenerates in both runners, and must still agree.
  for (const auto& [rollouts, horizon] : {std::pair{512, 20}, std::pair{1000, 33}, std::pair{256, 200}}) {
    for (const float lambda : {1e-5f, 10.0f, 1000.0f}) {
      RandomProblem rp(rng, horizon, model, true);
      rp.problem.rollouts = rollouts;
      rp.problem.lambda = lambda;
      std::vector<core::Control> a(horizon, core::Control{kNaN, {}}), b(horizon, core::Control{kNaN, {}});
      IterationStats sa, sb;
      BatchItem ia{&rp.problem, a.data(), &sa, nullptr}, ib{&rp.problem, b.data(), &sb, nullptr};
      stored.run(&ia, 1);
      regenerated.run(&ib, 1);
      EXPECT_GT(sa.weights.effective_samples, 0.0f);
      EXPECT_EQ(sa.weights.normalizer, sb.weights.normalizer) << "K=" << rollouts << " lambda " << lambda;
      for (int j = 0; j < horizon; ++j) {
        ASSERT_TRUE(std::isfinite(a[j].thrust)) << "j " << j;
        EXPECT_EQ(a[j].thrust, b[j].thrust) << "K=" << rollouts << " lambda " << lambda << " j " << j;
        EXPECT_EQ(a[j].body_rate.x, b[j].body_rate.x) << "j " << j;
        EXPECT_EQ(a[j].body_rate.y, b[j].body_rate.y) << "j " << j;
        EXPECT_EQ(a[j].body_rate.z, b[j].body_rate.z) << "j " << j;
      }
    }
  }
}

// Split blocks (inputs, dynamics and costs on different warps) and one rollout a thread compute
// the same costs with the same functions and combine the same groups of 32 in the same order at
// one block size: the same bits, so a drone's results do not depend on whether its batch was
// small enough to split (docs/gpu.md, "Split rollouts"). Costs too, bit for bit. Shapes: K below
// 32, K not a multiple of 32 (warps without rollouts), and the largest that still splits on a
// 132-SM card; and a drone alone (split) against the same drone beside a large one (not split).
TEST(GpuParity, SplitAndOneRolloutAThreadGiveTheSameBits) {
  SKIP_WITHOUT_GPU();
  const unsigned seed = testSeed();
  std::mt19937 rng(seed);
  const auto model = test::thesisModel();
  const int sms = probeCudaDevice().multiprocessors;
  struct Result {
    std::vector<core::Control> nominal;
    std::vector<float> costs;
    IterationStats stats;
    bool split = false;
  };
  const auto run = [](CudaBatchRunner& runner, std::vector<core::RolloutProblem*> problems) {
    std::vector<Result> out(problems.size());
    std::vector<BatchItem> items;
    for (size_t i = 0; i < problems.size(); ++i) {
      out[i].nominal.assign(problems[i]->horizon_steps, core::Control{kNaN, {kNaN, kNaN, kNaN}});
      out[i].costs.assign(problems[i]->rollouts, kNaN);
      out[i].stats.weights.normalizer = kNaN;
    }
    for (size_t i = 0; i < problems.size(); ++i)
      items.push_back({problems[i], out[i].nominal.data(), &out[i].stats, out[i].costs.data()});
    runner.run(items.data(), static_cast<int>(items.size()));
    for (auto& r : out) r.split = runner.lastTiming().split;
    return out;
  };
  const auto expectSameBits = [](const Result& got, const Result& expected) {
    EXPECT_EQ(got.stats.weights.normalizer, expected.stats.weights.normalizer);
    EXPECT_EQ(got.stats.weights.min_cost, expected.stats.weights.min_cost);
    EXPECT_EQ(got.stats.weights.effective_samples, expected.stats.weights.effective_samples);
    EXPECT_EQ(got.stats.weights.best_rollout, expected.stats.weights.best_rollout);
    EXPECT_EQ(got.stats.nominal_cost, expected.stats.nominal_cost);
    const CostMismatches m = costMismatches(got.costs, expected.costs);
    EXPECT_EQ(m.count, 0) << m.first;
    for (size_t j = 0; j < got.nominal.size(); ++j) {
      ASSERT_TRUE(std::isfinite(got.nominal[j].thrust)) << "j " << j;
      EXPECT_EQ(got.nominal[j].thrust, expected.nominal[j].thrust) << "j " << j;
      EXPECT_EQ(got.nominal[j].body_rate.x, expected.nominal[j].body_rate.x) << "j " << j;
      EXPECT_EQ(got.nominal[j].body_rate.y, expected.nominal[j].body_rate.y) << "j " << j;
      EXPECT_EQ(got.nominal[j].body_rate.z, expected.nominal[j].body_rate.z) << "j " << j;
    }
  };
  for (const int threads : {64, 128}) {
    CudaBatchRunner split({threads, CudaInputPath::kAuto, true, 0, true});
    CudaBatchRunner one({threads, CudaInputPath::kAuto, true, 0, false});
    for (const auto& [rollouts, horizon] :
         {std::pair{20, 12}, std::pair{300, 20}, std::pair{512, 20}, std::pair{1000, 33}, std::pair{32 * sms, 40}}) {
      for (const float lambda : {1e-5f, 10.0f, 1000.0f}) {
        for (const bool primitive : {false, true}) {
          SCOPED_TRACE(testing::Message() << "seed " << seed << ", " << threads << " threads, K=" << rollouts << " N="
                                          << horizon << " lambda " << lambda << (primitive ? " primitive" : " linear"));
          RandomProblem rp(rng, horizon, model, primitive);
          rp.problem.rollouts = rollouts;
          rp.problem.lambda = lambda;
          const Result alone_one = run(one, {&rp.problem})[0];
          const Result alone_split = run(split, {&rp.problem})[0];
          ASSERT_FALSE(alone_one.split);
          ASSERT_TRUE(alone_split.split);  // the shape must really have split
          expectSameBits(alone_split, alone_one);
          // Beside a drone with more groups than the card has multiprocessors: not split.
          RandomProblem big(rng, 20, model, primitive);
          big.problem.rollouts = 32 * sms + 32;
          const Result batched = run(split, {&big.problem, &rp.problem})[1];
          ASSERT_FALSE(batched.split);
          expectSameBits(batched, alone_split);
        }
      }
    }
  }
}

// --gpus 0,0: two batchers on one device stand for two GPUs; a session gets the same bits on
// either, as it would on GPU 0 and GPU 1 of one machine (issue 15 runs this on several GPUs).
TEST(GpuParity, SessionsOnEveryListedGpuGetTheSameBits) {
  SKIP_WITHOUT_GPU();
  const unsigned seed = testSeed();
  SCOPED_TRACE(testing::Message() << "MPPI_TEST_SEED=" << seed);
  std::mt19937 rng(seed);
  ThreadPool pool(2);
  std::vector<int> gpus;
  for (int i = 0; i < std::max(2, cudaDeviceCount()); ++i) gpus.push_back(i % cudaDeviceCount());
  service::BackendRegistry registry(pool, "cuda", {}, {}, gpus);
  ASSERT_EQ(registry.gpuCount(), static_cast<int>(gpus.size()));
  RandomProblem rp(rng, 20, test::thesisModel(), true);
  rp.problem.rollouts = 512;
  rp.problem.lambda = 10.0f;
  const SessionShape shape{512, problemDims(rp.problem)};
  std::vector<std::unique_ptr<RolloutBackend>> sessions;
  for (size_t i = 0; i < gpus.size(); ++i) {
    int gpu = -1;
    sessions.push_back(registry.create("cuda", shape, false, &gpu));
    EXPECT_EQ(gpu, static_cast<int>(i));  // equal work: one session on each, in order
  }
  std::vector<core::Control> first(20), other(20);
  sessions[0]->improve(rp.problem, first.data());
  for (size_t i = 1; i < sessions.size(); ++i) {
    sessions[i]->improve(rp.problem, other.data());
    for (int j = 0; j < 20; ++j) {
      EXPECT_EQ(first[j].thrust, other[j].thrust) << "gpu index " << i << " j " << j;
      EXPECT_EQ(first[j].body_rate.x, other[j].body_rate.x) << "gpu index " << i << " j " << j;
    }
  }
}

// A mission planner's update on the GPU backend: the waypoints still to fly replaced mid-flight.
TEST(GpuFlight, AnUpdateReplacesTheWaypointsOfAGpuSession) {
  SKIP_WITHOUT_GPU();
  ThreadPool pool(2);
  service::BackendRegistry backends(pool, "auto");
  ThreadPool executor(8);
  service::ServiceMetrics metrics("gpu-test");
  service::ControlService service(service::ServiceOptions{}, backends, executor, metrics);
  test::LoopbackServer server(&service);
  test::HandFlight flight(client::connect(server.address()), {{2, 0, 5}, {30, 30, 5}}, {0, 0, 5}, "cuda");
  ASSERT_EQ(flight.fly(200).waypoints_passed(), 1u);
  const auto ack = flight.stream().update(test::waypointUpdate(v1::SessionUpdate::WAYPOINT_CHANGE_REPLACE, {{2, 3, 5}}),
                                          std::chrono::seconds(30));
  ASSERT_TRUE(ack.has_value());
  const v1::Command c = flight.fly(1500);
  EXPECT_EQ(c.status(), v1::COMMAND_STATUS_TRACK_COMPLETE);
  EXPECT_EQ(c.waypoints_passed(), 2u);
  EXPECT_TRUE(flight.stream().close().ok());
}

TEST(GpuFlight, TheServerFliesTheIntegrationTrackOnTheGpu) {
  SKIP_WITHOUT_GPU();
  ThreadPool pool(4), executor(8);
  service::BackendRegistry backends(pool, "auto");
  ASSERT_TRUE(backends.hasCuda());
  ASSERT_EQ(backends.defaultBackend(), "cuda");
  service::ServiceMetrics metrics("test");
  service::ControlService service(service::ServiceOptions{}, backends, executor, metrics);
  test::LoopbackServer server(&service);
  auto channel = client::connect(server.address());
  core::TrackGeneratorParams gen;
  gen.waypoints = 5;
  sim::FlightOptions options;
  options.backend = "cuda";
  sim::FlightResult result;
  std::string error;
  ASSERT_TRUE(sim::flyTrack(channel, core::generateTrack(gen, 11), options, 1, &result, &error)) << error;
  EXPECT_TRUE(result.success) << result.waypoints_passed << "/" << result.waypoints_total;
  EXPECT_EQ(result.failsafe_steps, 0);
}

TEST(GpuFlight, TheServerFliesAPrimitiveGuidedTrackOnTheGpu) {
  SKIP_WITHOUT_GPU();
  ThreadPool pool(4), executor(8);
  service::BackendRegistry backends(pool, "auto");
  service::ServiceMetrics metrics("test");
  service::ControlService service(service::ServiceOptions{}, backends, executor, metrics);
  // From the working directory when it holds the checkout (the GPU machine runs the bundled
  // binary in a copy of it), else from the source tree it was built from.
  const std::string db_path =
      std::ifstream("data/primitives.db") ? "data/primitives.db" : std::string(MPPI_SOURCE_DIR) + "/data/primitives.db";
  db::LivePrimitiveIndex index(db_path);
  service::LivePrimitiveSource source(index, &metrics);
  service.setPrimitiveSource(&source);
  test::LoopbackServer server(&service);
  core::TrackGeneratorParams gen;
  gen.waypoints = 5;
  sim::FlightOptions options;
  options.backend = "cuda";
  options.settings.reference = core::ReferenceKind::kPrimitive;
  options.overrides = {"reference"};
  sim::FlightResult result;
  std::string error;
  ASSERT_TRUE(
      sim::flyTrack(client::connect(server.address()), core::generateTrack(gen, 11), options, 1, &result, &error))
      << error;
  EXPECT_TRUE(result.success) << result.waypoints_passed << "/" << result.waypoints_total;
  EXPECT_GT(result.primitive_steps, 0);
  EXPECT_EQ(result.failsafe_steps, 0);
}

}  // namespace
}  // namespace mppi
