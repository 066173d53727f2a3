#pragma once
// A BatchRunner without a GPU, for the batcher's and the backend registry's tests: it adds 1 to
// every updated nominal's thrust, takes 200 us a batch, and records what it was asked.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "server/mppi/cuda_batch_runner.hpp"

namespace mppi::test {

class FakeRunner final : public BatchRunner {
 public:
  void reserve(const BatchCapacity& c) override { reserved_drones = c.drones; }
  void run(BatchItem* items, int count) override {
    if (in_run.fetch_add(1) != 0) overlapping = true;  // the runner must never be used twice at once
    for (int i = 0; i < count; ++i) items[i].updated_nominal->thrust += 1.0f;
    std::this_thread::sleep_for(std::chrono::microseconds(200));  // a GPU batch takes time
    batches.fetch_add(1);
    largest = std::max(largest.load(), count);
    in_run.fetch_sub(1);
    if (fail_next.exchange(false)) throw std::runtime_error("device lost");
  }
  BatchTiming lastTiming() const override { return {}; }
  const CudaDeviceInfo& device() const override { return info; }

  CudaDeviceInfo info;
  std::atomic<int> in_run{0}, batches{0}, largest{0};
  std::atomic<bool> overlapping{false}, fail_next{false};
  int reserved_drones = 0;
};

}  // namespace mppi::test
