#pragma once
// `mppi-db seed`'s work (track_seeding.hpp) for a program that runs threads: a helper process,
// forked while the caller still has one thread, that solves each request in a fresh child of its
// own and reports the outcomes over a pipe. Why processes: IPOPT 3.11 with MUMPS keeps global
// state and is not thread-safe (the generator forks its workers for the same reason), a solver
// that crashes or leaks must not take the server's drones with it, and fork() is only safe in a
// single-threaded process - the helper stays one, the server never forks again.
#include <sys/types.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "db/track_seeding.hpp"

namespace mppi::db {

/// The helper is gone (stopped, killed, crashed): no request can be served any more.
struct SeedingHelperGone : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class SeedingProcess {
 public:
  /// Forks the helper for the database at `db_path` (opened read-write per request, so a file
  /// that cannot be written fails each request with SQLite's message, not the start). Call it
  /// before the program starts any thread. Throws std::runtime_error when the fork fails.
  explicit SeedingProcess(std::string db_path);
  /// Stops the helper (stop()) and reaps it.
  ~SeedingProcess();
  SeedingProcess(const SeedingProcess&) = delete;
  SeedingProcess& operator=(const SeedingProcess&) = delete;

  /// Solves and stores every triplet of `track` (seedTrackPrimitives) and returns the outcomes.
  /// Blocks until done; calls are served one at a time. Throws std::invalid_argument for a
  /// request seedTrackPrimitives refuses (unknown model, too few waypoints), SeedingHelperGone
  /// when the helper is gone and std::runtime_error when the solve failed otherwise (its
  /// process died, the file could not be opened); the primitives solved before stay stored.
  std::vector<SeedOutcome> seed(const core::Track& track, const SeedParams& params);

  /// Ends the solve under way, if any (its child killed; what it stored stays): the seed() that
  /// waits on it throws std::runtime_error, and the helper serves the next request. For a caller
  /// that left mid-solve; any thread. False when no solve was under way (or not yet started:
  /// ask again).
  bool cancelSolve();
  /// Ends the helper and the solve it is on (what was solved is stored: each primitive is
  /// committed as it comes); a seed() waiting on it returns with std::runtime_error. Any thread.
  void stop();

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  pid_t helper_ = -1;
  int socket_ = -1;               ///< requests out; outcome lines back, then "done", "invalid ..." or "error ..."
  std::FILE* replies_ = nullptr;  ///< socket_ read line by line
  bool gone_ = false;             ///< the replies ended: the helper is dead
  std::atomic<pid_t> solving_child_{0};  ///< the solve under way (the helper's "child" reply)
  std::mutex call_mutex_;
};

}  // namespace mppi::db
