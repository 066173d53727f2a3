#pragma once
// Admission control and idle sessions (issue 12): the operator caps sessions, sessions per peer
// and rollout work per session and in total; a session over a cap is refused with
// RESOURCE_EXHAUSTED naming it. Every stream is registered as it opens, before its config, with
// its last activity, so that the caps count streams that never send a config and one that sends
// nothing for longer than the idle timeout is closed (and counted) whether configured or not.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace mppi::service {

struct AdmissionLimits {
  int max_sessions = 1024;          ///< sessions at once (0: no cap)
  int max_sessions_per_peer = 256;  ///< per client host (the peer address without its port)
  /// Rollout work of one iteration, K * N * (1 + obstacles): the cost of a step grows with all
  /// three. 2^22 allows K=4096, N=100, 9 obstacles (defaults: 512 * 40 = 20480).
  double max_work_per_session = 4194304.0;
  double max_total_work = 268435456.0;  ///< the sum over admitted sessions (2^28)
  double idle_timeout_s = 30.0;         ///< no state for this long closes a session (0: never)
  /// A session older than this ends with DEADLINE_EXCEEDED at its next state (0: no limit), so
  /// that no client holds its share of the server for good.
  double max_session_s = 0.0;
  /// Sessions with more work than this are bulk: their CPU solves run at the lowest priority
  /// (SCHED_IDLE) so that a few heavy clients cannot take the cores from the 100 Hz drones. 2^20
  /// keeps K=4096 N=40 with 5 obstacles interactive.
  double bulk_work = 1048576.0;
};

/// K * N * (1 + obstacles).
double sessionWork(int rollouts, int horizon_steps, int obstacles);
/// "ipv4:10.0.0.2:51234" -> "ipv4:10.0.0.2", "ipv6:[::1]:5" -> "ipv6:[::1]".
std::string peerHost(const std::string& peer);

class Admission {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Admission(AdmissionLimits limits) : limits_(limits) {}
  Admission(const Admission&) = delete;
  Admission& operator=(const Admission&) = delete;

  /// What a stream says when its idle time is up (CloseIdle, called under the admission's lock).
  enum class IdleReply {
    kClosed,  ///< it ended the stream with its own status
    kBusy,    ///< the server is solving its step: the client waits on us, it is not idle
    kCannot,  ///< neither (e.g. a write the client does not read): the stream is cancelled
  };
  using CloseIdle = std::function<IdleReply()>;
  /// Registers a stream as it opens (work 0), or returns a RESOURCE_EXHAUSTED status naming the
  /// session or per-peer cap (id untouched). A finding of the fuzzer: streams that never sent a
  /// config were neither capped nor closed when idle, so a client could hold any number for good.
  grpc::Status open(const std::string& peer, grpc::CallbackServerContext* context, CloseIdle close_idle,
                    std::uint64_t* id);
  /// The session's config: its work against the per-session and total caps (RESOURCE_EXHAUSTED
  /// naming the cap, the stream's registration unchanged).
  grpc::Status admitWork(std::uint64_t id, double work);
  /// The session sent something: its idle clock starts again.
  void touch(std::uint64_t id);
  /// Forgets a session (from its reactor's OnDone, before the context goes away).
  void release(std::uint64_t id);
  /// Closes every stream idle for longer than the timeout; returns how many.
  int cancelIdle(Clock::time_point now);

  const AdmissionLimits& limits() const { return limits_; }
  int sessions() const;
  double totalWork() const;

 private:
  struct Entry {
    std::string peer;
    double work = 0.0;
    Clock::time_point last_activity;
    grpc::CallbackServerContext* context = nullptr;
    CloseIdle close_idle;
    bool cancelled = false;
  };
  AdmissionLimits limits_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, Entry> sessions_;
  std::map<std::string, int> per_peer_;
  double total_work_ = 0.0;
  std::uint64_t next_id_ = 0;
};

}  // namespace mppi::service
