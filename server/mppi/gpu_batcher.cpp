#include "server/mppi/gpu_batcher.hpp"

#include <algorithm>
#include <utility>

namespace mppi {

GpuBatcher::GpuBatcher(std::unique_ptr<BatchRunner> runner, BatchObserver observer)
    : runner_(std::move(runner)), observer_(std::move(observer)) {}

void GpuBatcher::releaseSession(const SessionShape& shape) {
  std::lock_guard<std::mutex> lock(mutex_);
  --capacity_.drones;
  capacity_.rollouts -= shape.rollouts;  // the maxima stay: memory is kept at its high-water mark
  active_work_.fetch_sub(static_cast<long>(shape.rollouts) * shape.dims.horizon_steps);
}

void GpuBatcher::reserveSession(const SessionShape& shape) {
  std::unique_lock<std::mutex> lock(mutex_);
  ++capacity_.drones;
  capacity_.rollouts += shape.rollouts;
  active_work_.fetch_add(static_cast<long>(shape.rollouts) * shape.dims.horizon_steps);
  ProblemDims& m = capacity_.max_dims;
  m.horizon_steps = std::max(m.horizon_steps, shape.dims.horizon_steps);
  m.waypoints = std::max(m.waypoints, shape.dims.waypoints);
  m.obstacles = std::max(m.obstacles, shape.dims.obstacles);
  // Size for every session started so far (all may share one batch); the runner is only touched
  // while no batch runs.
  idle_.wait(lock, [this] { return !running_; });
  runner_->reserve(capacity_);
}

void GpuBatcher::submit(const BatchItem& item) {
  Pending self;
  self.item = item;
  self.submitted = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  queue_.push_back(&self);
  std::vector<Pending*> batch;
  std::vector<BatchItem> items;
  while (!self.done) {
    const bool first = !queue_.empty() && queue_.front() == &self;
    if (running_ || (!self.lead && !first)) {
      self.wake.wait(
          lock, [&] { return self.done || self.lead || (!running_ && !queue_.empty() && queue_.front() == &self); });
      continue;
    }
    running_ = true;  // lead one batch: everything queued now
    self.lead = false;
    batch.swap(queue_);
    queue_.clear();
    lock.unlock();
    items.clear();
    for (auto* p : batch) items.push_back(p->item);
    std::exception_ptr error;
    try {
      const auto started = std::chrono::steady_clock::now();
      runner_->run(items.data(), static_cast<int>(items.size()));
      if (observer_) {
        BatchTiming t = runner_->lastTiming();
        t.host_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        t.waited_s.reserve(batch.size());
        for (const auto* p : batch) t.waited_s.push_back(std::chrono::duration<double>(started - p->submitted).count());
        observer_(t);
      }
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    running_ = false;
    for (auto* p : batch) {
      p->error = error;
      p->done = true;
      if (p != &self) p->wake.notify_one();
    }
    batch.clear();
    if (!queue_.empty()) {  // sessions that arrived meanwhile: the oldest leads the next batch
      queue_.front()->lead = true;
      queue_.front()->wake.notify_one();
    }
    idle_.notify_all();
  }
  if (self.error) std::rethrow_exception(self.error);
}

}  // namespace mppi
