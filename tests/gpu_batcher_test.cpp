// The batching logic without a GPU: a fake runner records batches; many sessions submit at once.
#include "server/mppi/gpu_batcher.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "tests/support/fake_batch_runner.hpp"

namespace mppi {
namespace {

using test::FakeRunner;

TEST(GpuBatcher, EverySubmissionRunsOnceAndConcurrentOnesShareBatches) {
  auto runner = std::make_unique<FakeRunner>();
  FakeRunner* fake = runner.get();
  GpuBatcher batcher(std::move(runner));
  batcher.reserveSession({512, {20, 2, 0}});
  EXPECT_EQ(fake->reserved_drones, 1);
  constexpr int kSessions = 64, kSteps = 50;
  std::vector<core::Control> results(kSessions);
  std::vector<std::thread> sessions;
  for (int s = 0; s < kSessions; ++s)
    sessions.emplace_back([&, s] {
      for (int i = 0; i < kSteps; ++i) {
        BatchItem item;
        item.updated_nominal = &results[s];
        batcher.submit(item);
      }
    });
  for (auto& t : sessions) t.join();
  for (const auto& r : results) EXPECT_FLOAT_EQ(r.thrust, static_cast<float>(kSteps));
  EXPECT_FALSE(fake->overlapping);
  EXPECT_GT(fake->largest.load(), 1);                   // sessions shared launches
  EXPECT_LT(fake->batches.load(), kSessions * kSteps);  // fewer launches than iterations
}

TEST(GpuBatcher, AFailedBatchReportsToItsSessionsAndTheNextOneRuns) {
  auto runner = std::make_unique<FakeRunner>();
  FakeRunner* fake = runner.get();
  GpuBatcher batcher(std::move(runner));
  core::Control out;
  BatchItem item;
  item.updated_nominal = &out;
  fake->fail_next = true;
  EXPECT_THROW(batcher.submit(item), std::runtime_error);
  EXPECT_NO_THROW(batcher.submit(item));
}

}  // namespace
}  // namespace mppi
