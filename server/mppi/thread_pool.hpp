#pragma once
// A fixed pool of worker threads with a blocking parallel-for. Safe to call from several
// threads at once (several control sessions share one pool); the caller works too.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace mppi {

class ThreadPool {
 public:
  /// `threads` is the total parallelism including the calling thread (1: no workers).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  /// Calls fn(begin, end) over [0, count) in chunks of `grain`; returns when all are done.
  void parallelFor(int count, int grain, const std::function<void(int, int)>& fn);
  /// Runs `task` on a worker later (inline, now, when the pool has no workers).
  void post(std::function<void()> task);

 private:
  void workerLoop();

  std::vector<std::thread> workers_;
  std::deque<std::function<void()>> queue_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
};

}  // namespace mppi
