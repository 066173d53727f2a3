#pragma once
// A control session that survives the death of its server (issue 14, "past one box"). The
// channel balances over several servers (client::connect: round_robin with gRPC health
// checking, over a name that resolves to several addresses: dns:///mppi.example:50051 or
// ipv4:10.0.0.1:50051,10.0.0.2:50051); a session's stream stays on the server that accepted it.
// When that stream breaks, the session is reopened through the same channel, which sends it to
// a healthy server, with the config resent for the waypoints not yet passed, and the last state
// is sent again: the command stream continues. Waypoint counts in the commands stay those of the
// whole track.
#include <chrono>
#include <memory>
#include <optional>

#include "client/control_client.hpp"

namespace mppi::client {

class FailoverSession {
 public:
  struct Options {
    /// How long a broken session may take to resume before the caller is told it ended.
    std::chrono::milliseconds resume_within{1000};
    std::chrono::milliseconds open_timeout{5000};  ///< the first open
  };

  /// Opens the session (as ControlStream::open); nullptr with `status` set when it is refused.
  static std::unique_ptr<FailoverSession> open(const std::shared_ptr<grpc::Channel>& channel,
                                               const v1::SessionConfig& config, v1::SessionAccepted* accepted,
                                               grpc::Status* status, Options options);
  static std::unique_ptr<FailoverSession> open(const std::shared_ptr<grpc::Channel>& channel,
                                               const v1::SessionConfig& config, v1::SessionAccepted* accepted,
                                               grpc::Status* status) {
    return open(channel, config, accepted, status, Options{});
  }

  /// Sends one state, resuming first when the stream is broken; false once it cannot resume.
  bool send(const v1::DroneState& state);
  /// The next command within `timeout`, resuming (and sending the last state again) when the
  /// stream breaks meanwhile; nothing after the timeout or once the session cannot resume.
  std::optional<v1::Command> receive(std::chrono::microseconds timeout);
  /// Half-closes and returns the final status: the current stream's, or why the session ended.
  grpc::Status close();
  /// The session has ended and could not be resumed (or was closed).
  bool ended() const;

  int failovers() const { return failovers_; }
  /// The longest time from a broken stream to the resumed session's acceptance [s].
  double longestResumeS() const { return longest_resume_s_; }
  /// Why the last resume failed, empty when none did.
  const std::string& resumeError() const { return resume_error_; }

 private:
  FailoverSession() = default;
  bool resume();
  v1::Command offset(v1::Command command);

  std::shared_ptr<grpc::Channel> channel_;
  v1::SessionConfig config_;
  Options options_;
  std::unique_ptr<ControlStream> stream_;
  std::optional<v1::DroneState> last_state_;
  int passed_before_ = 0;     ///< waypoints passed in earlier streams
  int passed_in_stream_ = 0;  ///< ... and in this one (from its last command)
  bool dead_ = false;
  grpc::Status final_status_;
  int failovers_ = 0;
  double longest_resume_s_ = 0.0;
  std::string resume_error_;
};

}  // namespace mppi::client
