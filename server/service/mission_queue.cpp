#include "server/service/mission_queue.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <optional>
#include <stdexcept>

#include "server/service/log.hpp"

namespace mppi::service {

MissionQueue::MissionQueue(db::SeedingProcess& solver, db::LivePrimitiveIndex& index, size_t max_waiting)
    : solver_(solver), index_(index), max_waiting_(max_waiting), worker_([this] { serve(); }) {}

MissionQueue::~MissionQueue() {
  stop();
  worker_.join();
}

void MissionQueue::stop() {
  std::deque<Mission> left;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    left.swap(waiting_);
  }
  solver_.stop();
  wake_.notify_all();
  for (Mission& m : left) answer(m, stoppedResult());
}

MissionResult MissionQueue::stoppedResult() {
  MissionResult r;
  r.failure = MissionResult::Failure::kSolverGone;
  r.message = "the server is stopping";
  return r;
}

MissionResult MissionQueue::cancelledResult() {
  MissionResult r;
  r.failure = MissionResult::Failure::kCancelled;
  r.message = "the caller left before its turn";
  return r;
}

bool MissionQueue::submit(core::Track track, db::SeedParams params, Done done, std::function<bool()> cancelled) {
  std::deque<Mission> left;     // missions whose callers left, answered outside the lock
  std::optional<Mission> stopped;  // this one, when the solver is gone
  bool queued = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Mission mission{std::move(track), std::move(params), std::move(done), std::move(cancelled)};
    if (stopping_) {
      stopped.emplace(std::move(mission));
    } else {
      // A full queue first drops the missions whose callers left: the fuzzer filled it with
      // requests it then cancelled, and the queue refused everyone else until their turns came.
      if (waiting_.size() >= max_waiting_) {
        const auto gone = std::stable_partition(waiting_.begin(), waiting_.end(),
                                                [](const Mission& m) { return !m.cancelled || !m.cancelled(); });
        std::move(gone, waiting_.end(), std::back_inserter(left));
        waiting_.erase(gone, waiting_.end());
      }
      queued = waiting_.size() < max_waiting_;
      if (queued) {
        waiting_.push_back(std::move(mission));
        wake_.notify_one();
      }
    }
  }
  for (Mission& m : left) answer(m, cancelledResult());
  if (stopped) answer(*stopped, stoppedResult());
  return queued || stopped.has_value();
}

void MissionQueue::serve() {
  for (;;) {
    Mission m;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !waiting_.empty(); });
      if (stopping_) return;
      m = std::move(waiting_.front());
      waiting_.pop_front();
    }
    const auto t0 = std::chrono::steady_clock::now();
    MissionResult r;
    if (m.cancelled && m.cancelled()) {
      answer(m, cancelledResult());
      continue;
    }
    // A caller that leaves mid-solve: its solve is stopped (asked every 100 ms, since the solve
    // may not have started when it left). It held the solver for minutes after its caller left.
    bool solved = false, stopped_for_caller = false;
    std::mutex watch_mutex;
    std::condition_variable watch_wake;
    std::thread watcher;
    if (m.cancelled)
      watcher = std::thread([&] {
        std::unique_lock<std::mutex> lock(watch_mutex);
        while (!watch_wake.wait_for(lock, std::chrono::milliseconds(100), [&] { return solved; }))
          if (m.cancelled() && solver_.cancelSolve()) stopped_for_caller = true;
      });
    try {
      r.outcomes = solver_.seed(m.track, m.params);
    } catch (const std::invalid_argument& e) {
      r.failure = MissionResult::Failure::kRefused;
      r.message = e.what();
    } catch (const db::SeedingHelperGone& e) {
      r.failure = MissionResult::Failure::kSolverGone;
      r.message = e.what();
    } catch (const std::exception& e) {
      r.failure = MissionResult::Failure::kFailed;
      r.message = e.what();
    }
    if (watcher.joinable()) {
      {
        std::lock_guard<std::mutex> lock(watch_mutex);
        solved = true;
      }
      watch_wake.notify_all();
      watcher.join();
    }
    if (stopped_for_caller && r.failure == MissionResult::Failure::kFailed) {
      r.failure = MissionResult::Failure::kCancelled;
      r.message = "the caller left during the solve: stopped (the primitives stored before stay)";
    }
    // The answer promises that queries see the new primitives (and course flight). A refused
    // request stored none, nor did a course whose triplets and flight were all there; a helper
    // that failed or went away may have stored some before.
    const bool may_have_stored =
        r.failure == MissionResult::Failure::kNone
            ? std::any_of(r.outcomes.begin(), r.outcomes.end(), [](const db::SeedOutcome& o) { return o.stored; })
            : r.failure != MissionResult::Failure::kRefused;
    try {
      if (may_have_stored) index_.refresh();
    } catch (const std::exception& e) {
      if (r.failure == MissionResult::Failure::kNone) {
        r.failure = MissionResult::Failure::kFailed;
        r.message = std::string("stored, but the index cannot reload the file: ") + e.what();
      }
    }
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    answer(m, std::move(r));
  }
}

void MissionQueue::answer(Mission& m, MissionResult r) {
  try {
    m.done(std::move(r));
  } catch (const std::exception& e) {  // the thread serves the others: never let one end it
    logLine(std::string("mission queue: answering a mission failed: ") + e.what());
  }
}

}  // namespace mppi::service
