#pragma once
// Missions waiting for their own primitives (PrepareMission): one thread hands them to the
// seeding helper in turn, makes the live index load what was stored before it answers (so the
// next query, the drone's first, already finds them), and calls the request back. The gRPC
// threads only queue; a full queue refuses at once instead of keeping a caller waiting.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "db/primitive_index.hpp"
#include "db/seeding_process.hpp"

namespace mppi::service {

/// How a mission came out: failed, or the outcome per triplet.
struct MissionResult {
  enum class Failure {
    kNone,
    kRefused,     ///< the request cannot be served as it is (unknown model, ...)
    kFailed,      ///< the solve failed (its process died, the file could not be written)
    kSolverGone,  ///< the helper is gone: the server solves no more missions
    kCancelled,   ///< the caller left (deadline, cancel) while it waited: not solved
  };
  Failure failure = Failure::kNone;
  std::string message;  ///< why, when it failed
  std::vector<db::SeedOutcome> outcomes;
  double wall_s = 0.0;  ///< from the start of the solve to the index holding the primitives
};

class MissionQueue {
 public:
  using Done = std::function<void(MissionResult)>;

  MissionQueue(db::SeedingProcess& solver, db::LivePrimitiveIndex& index, size_t max_waiting = 8);
  /// stop(), then waits for the thread.
  ~MissionQueue();
  MissionQueue(const MissionQueue&) = delete;
  MissionQueue& operator=(const MissionQueue&) = delete;

  /// Stops the helper (a solve under way ends; what it stored stays) and answers every mission
  /// still waiting, and each one submitted later, with kSolverGone. Any thread; idempotent.
  void stop();

  /// Queues a mission; false (and `done` never called) when max_waiting are already waiting
  /// whose callers are still there (a full queue answers those that left kCancelled first).
  /// `cancelled` is asked when its turn comes: a caller that left is answered kCancelled
  /// instead of keeping the solver (one mission at a time) from the others.
  bool submit(core::Track track, db::SeedParams params, Done done, std::function<bool()> cancelled = {});

 private:
  struct Mission {
    core::Track track;
    db::SeedParams params;
    Done done;
    std::function<bool()> cancelled;
  };
  void serve();
  static void answer(Mission& m, MissionResult r);
  static MissionResult stoppedResult();
  static MissionResult cancelledResult();

  db::SeedingProcess& solver_;
  db::LivePrimitiveIndex& index_;
  size_t max_waiting_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Mission> waiting_;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace mppi::service
