#pragma once
// Gathers the iterations of every session that has a fresh state and runs them in one GPU
// launch. No dispatcher thread: the first session to arrive while the GPU is idle leads the
// batch (it takes everything queued, runs it, wakes the others), so a lone drone pays no thread
// hand-off, and sessions that arrive meanwhile form the next batch. A session waits only for
// the batch it joined: one that sends no state (a slow or dead client) holds nobody up.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "server/mppi/cuda_batch_runner.hpp"

namespace mppi {

class GpuBatcher {
 public:
  /// Called after every batch with its size, device time, host time and each drone's wait (metrics).
  using BatchObserver = std::function<void(const BatchTiming&)>;

  explicit GpuBatcher(std::unique_ptr<BatchRunner> runner, BatchObserver observer = {});

  /// Runs `item` in a batch and returns when its result is written; rethrows errors.
  void submit(const BatchItem& item);
  /// Sizes device memory for one more session (at session start, never per step); memory is
  /// kept at its high-water mark, releaseSession() only lowers the totals.
  void reserveSession(const SessionShape& shape);
  void releaseSession(const SessionShape& shape);
  const CudaDeviceInfo& device() const { return runner_->device(); }
  /// Rollout steps (K x N) of the sessions it holds: the load a new session is placed by.
  long activeWork() const { return active_work_.load(); }

 private:
  /// One waiting session. Each has its own condition variable: a finished batch wakes exactly
  /// its sessions and the next leader, not every session queued (with hundreds of drones a
  /// shared notify_all made every batch pay hundreds of wake-ups).
  struct Pending {
    BatchItem item;
    std::chrono::steady_clock::time_point submitted;
    bool done = false;
    bool lead = false;  ///< told to lead the next batch
    std::exception_ptr error;
    std::condition_variable wake;
  };

  std::unique_ptr<BatchRunner> runner_;
  BatchObserver observer_;
  std::mutex mutex_;
  std::condition_variable idle_;  ///< for reserveSession: the runner is free
  std::vector<Pending*> queue_;
  bool running_ = false;  ///< a leader is using the runner
  BatchCapacity capacity_;
  std::atomic<long> active_work_{0};
};

}  // namespace mppi
