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
  /// `background`: the workers run at the lowest CPU priority (SCHED_IDLE), for work that must
  /// not take cores from the rest (bulk sessions, issue 12).
  explicit ThreadPool(int threads, bool background = false);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  bool background() const { return background_; }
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
  bool background_ = false;
};

}  // namespace mppi
