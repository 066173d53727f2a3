#include "server/mppi/thread_pool.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <memory>

namespace mppi {

ThreadPool::ThreadPool(int threads, bool background) : background_(background) {
  for (int i = 1; i < std::max(1, threads); ++i)
    workers_.emplace_back([this] {
      // SCHED_IDLE: runs only on cores nothing else wants, and yields at once when a normal
      // thread wakes. Beside four bulk sessions on 2 cores (fleet_bench --abusive 4) a 100 Hz
      // drone had 586 of 1950 steps late at equal priority, 45 with nice 19, 12 with SCHED_IDLE.
      // Entering it needs no privilege; a failure only costs the priority, never the work.
      if (background_) {
        sched_param none{};
        pthread_setschedparam(pthread_self(), SCHED_IDLE, &none);
      }
      workerLoop();
    });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::workerLoop() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_ && queue_.empty()) return;
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    task();
  }
}

namespace {
// Shared by the caller and the helpers it posts; helpers that start after all chunks are taken
// only touch this block, which outlives them through the shared_ptr.
struct ForJob {
  const std::function<void(int, int)>* fn = nullptr;
  int count = 0;
  int grain = 1;
  int chunks = 0;
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex mutex;
  std::condition_variable finished;

  void work() {
    for (int c = next.fetch_add(1); c < chunks; c = next.fetch_add(1)) {
      const int begin = c * grain;
      (*fn)(begin, std::min(count, begin + grain));
      if (done.fetch_add(1) + 1 == chunks) {
        std::lock_guard<std::mutex> lock(mutex);
        finished.notify_all();
      }
    }
  }
};
}  // namespace

void ThreadPool::post(std::function<void()> task) {
  if (workers_.empty()) {
    task();
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(task));
  }
  wake_.notify_one();
}

void ThreadPool::parallelFor(int count, int grain, const std::function<void(int, int)>& fn) {
  if (count <= 0) return;
  grain = std::max(1, grain);
  const int chunks = (count + grain - 1) / grain;
  if (workers_.empty() || chunks == 1) {
    fn(0, count);
    return;
  }
  auto job = std::make_shared<ForJob>();
  job->fn = &fn;
  job->count = count;
  job->grain = grain;
  job->chunks = chunks;
  const int helpers = std::min(static_cast<int>(workers_.size()), chunks - 1);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (int i = 0; i < helpers; ++i) queue_.emplace_back([job] { job->work(); });
  }
  if (helpers == 1)
    wake_.notify_one();
  else
    wake_.notify_all();
  job->work();
  std::unique_lock<std::mutex> lock(job->mutex);
  job->finished.wait(lock, [&] { return job->done.load() == chunks; });
}

}  // namespace mppi
