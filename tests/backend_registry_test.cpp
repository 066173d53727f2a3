// Several GPUs in one server (issue 14), without a GPU: the registry over fake runners, one per
// listed ordinal. Sessions go to the GPU holding the least work, ties to the lowest index; a
// session's end frees its share; batches are observed with their GPU's index.
#include "server/service/backend_registry.hpp"

#include <gtest/gtest.h>

#include <map>
#include <mutex>

#include "server/service/service_metrics.hpp"
#include "tests/support/fake_batch_runner.hpp"

namespace mppi {
namespace {

struct FakeGpus {
  std::vector<test::FakeRunner*> runners;
  service::BackendRegistry::RunnerFactory factory() {
    return [this](int ordinal) {
      auto r = std::make_unique<test::FakeRunner>();
      r->info.available = true;
      r->info.description = "fake GPU " + std::to_string(ordinal);
      runners.push_back(r.get());
      return std::unique_ptr<BatchRunner>(std::move(r));
    };
  }
};

TEST(BackendRegistry, SessionsGoToTheLeastLoadedGpuAndComeBackWhenOneEnds) {
  ThreadPool pool(1);
  FakeGpus fakes;
  std::mutex mutex;
  std::map<int, int> batches_by_gpu;
  service::BackendRegistry registry(
      pool, "cuda",
      [&](int gpu, const BatchTiming&) {
        std::lock_guard<std::mutex> lock(mutex);
        ++batches_by_gpu[gpu];
      },
      {}, {0, 0, 1}, fakes.factory());  // ordinal 0 listed twice: three batchers
  ASSERT_EQ(registry.gpuCount(), 3);
  EXPECT_EQ(registry.devices(),
            (std::vector<std::string>{"cuda:0 fake GPU 0", "cuda:0 fake GPU 0", "cuda:1 fake GPU 1"}));
  EXPECT_EQ(registry.available().front(), "cuda");
  const SessionShape big{2048, {20, 2, 0}}, small{512, {20, 2, 0}};
  int gpu = -1;
  auto a = registry.create("cuda", big, false, &gpu);
  EXPECT_EQ(gpu, 0);
  auto b = registry.create("cuda", small, false, &gpu);
  EXPECT_EQ(gpu, 1);
  auto c = registry.create("cuda", small, false, &gpu);
  EXPECT_EQ(gpu, 2);
  auto d = registry.create("cuda", small, false, &gpu);  // 1 and 2 hold 512 x 20 each, 0 holds 2048 x 20
  EXPECT_EQ(gpu, 1);
  b.reset();
  d.reset();  // GPU 1 is empty again
  auto e = registry.create("cuda", small, false, &gpu);
  EXPECT_EQ(gpu, 1);
  registry.create("cpu", small, false, &gpu);
  EXPECT_EQ(gpu, -1);

  // Each session's iteration runs on its own GPU's runner, observed under that GPU's index.
  std::vector<core::Control> nominal(20), updated(20);
  core::RolloutProblem problem;
  problem.rollouts = 512;
  problem.horizon_steps = 20;
  problem.nominal = nominal.data();
  for (auto* backend : {a.get(), c.get(), e.get()}) backend->improve(problem, updated.data());
  EXPECT_EQ(fakes.runners[0]->batches.load(), 1);
  EXPECT_EQ(fakes.runners[1]->batches.load(), 1);
  EXPECT_EQ(fakes.runners[2]->batches.load(), 1);
  EXPECT_EQ(batches_by_gpu, (std::map<int, int>{{0, 1}, {1, 1}, {2, 1}}));
}

TEST(BackendRegistry, GpuBatchMetricsCarryTheirGpu) {
  service::ServiceMetrics metrics("test");
  auto batch = [](int drones, double gpu_s) {
    BatchTiming t;
    t.drones = drones;
    t.gpu_s = gpu_s;
    t.host_s = 2 * gpu_s;
    t.waited_s.assign(drones, 1e-6);
    return t;
  };
  metrics.observeGpuBatch(0, batch(3, 1e-5));
  metrics.observeGpuBatch(1, batch(5, 2e-5));
  metrics.observeGpuBatch(1, batch(7, 2e-5));
  std::map<std::string, double> sums, waits;
  for (const auto& family : metrics.registry()->Collect()) {
    for (const auto& m : family.metric) {
      if (family.name == "mppi_gpu_batch_drones") sums[m.label.at(0).value] = m.histogram.sample_sum;
      if (family.name == "mppi_gpu_batch_wait_seconds")
        waits[m.label.at(0).value] = static_cast<double>(m.histogram.sample_count);
    }
  }
  EXPECT_EQ(sums, (std::map<std::string, double>{{"0", 3.0}, {"1", 12.0}}));
  EXPECT_EQ(waits, (std::map<std::string, double>{{"0", 3.0}, {"1", 12.0}}));  // one wait per drone
}

TEST(BackendRegistry, ACpuOnlyRegistryOffersNoGpu) {
  ThreadPool pool(1);
  service::BackendRegistry registry(pool, "cpu");
  EXPECT_FALSE(registry.hasCuda());
  EXPECT_EQ(registry.gpuCount(), 0);
  EXPECT_TRUE(registry.devices().empty());
  EXPECT_EQ(registry.create("cuda", {512, {20, 2, 0}}), nullptr);
}

}  // namespace
}  // namespace mppi
