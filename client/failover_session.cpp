#include "client/failover_session.hpp"

#include <algorithm>

namespace mppi::client {

using Clock = std::chrono::steady_clock;

std::unique_ptr<FailoverSession> FailoverSession::open(const std::shared_ptr<grpc::Channel>& channel,
                                                       const v1::SessionConfig& config, v1::SessionAccepted* accepted,
                                                       grpc::Status* status, Options options) {
  auto stream = ControlStream::open(channel, config, accepted, status, options.open_timeout);
  if (!stream) return nullptr;
  std::unique_ptr<FailoverSession> s(new FailoverSession());
  s->channel_ = channel;
  s->config_ = config;
  s->options_ = options;
  s->stream_ = std::move(stream);
  return s;
}

v1::Command FailoverSession::offset(v1::Command c) {
  passed_in_stream_ = static_cast<int>(c.waypoints_passed());
  c.set_waypoints_passed(c.waypoints_passed() + static_cast<std::uint32_t>(passed_before_));
  c.set_next_waypoint(c.next_waypoint() + static_cast<std::uint32_t>(passed_before_));
  return c;
}

bool FailoverSession::resume() {
  if (dead_) return false;
  const auto broke = Clock::now();
  // Only a server that went away (UNAVAILABLE: killed, unreachable, shutting down) is left for
  // another; a session the server ended on purpose (a refused state, a controller failure) ends.
  const grpc::Status why = stream_->close();
  if (why.error_code() != grpc::StatusCode::UNAVAILABLE) {
    final_status_ = why;
    dead_ = true;
    return false;
  }
  const auto deadline = broke + options_.resume_within;
  passed_before_ += passed_in_stream_;
  passed_in_stream_ = 0;
  // The remaining track: what the server accepted minus what the drone has passed.
  v1::SessionConfig config = config_;
  auto* waypoints = config.mutable_waypoints_m();
  const int drop = std::min(passed_before_, waypoints->size());
  waypoints->DeleteSubrange(0, drop);
  stream_.reset();  // closed above
  grpc::Status status;
  while (Clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    stream_ = ControlStream::open(channel_, config, nullptr, &status, std::max(left, std::chrono::milliseconds(1)));
    if (stream_) break;
    // UNAVAILABLE: the balancer had not yet seen the server go; anything else is final.
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE) break;
  }
  if (!stream_) {
    resume_error_ = "could not resume the session within " + std::to_string(options_.resume_within.count()) +
                    " ms: " + status.error_message() + " (code " + std::to_string(status.error_code()) + ")";
    final_status_ = {grpc::StatusCode::UNAVAILABLE, "server lost (" + why.error_message() + "); " + resume_error_};
    dead_ = true;
    return false;
  }
  ++failovers_;
  longest_resume_s_ = std::max(longest_resume_s_, std::chrono::duration<double>(Clock::now() - broke).count());
  return true;
}

bool FailoverSession::send(const v1::DroneState& state) {
  last_state_ = state;
  if (dead_) return false;
  if (!stream_->ended() && stream_->send(state)) return true;
  return resume() && stream_->send(state);
}

std::optional<v1::Command> FailoverSession::receive(std::chrono::microseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!dead_) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    if (left.count() <= 0) return std::nullopt;
    if (auto command = stream_->receive(left)) return offset(std::move(*command));
    if (!stream_->ended()) return std::nullopt;  // timed out on a live stream
    // Broken (the server went away, or refused the state): resume and ask again.
    if (!resume()) return std::nullopt;
    if (last_state_ && !stream_->send(*last_state_)) continue;
  }
  return std::nullopt;
}

grpc::Status FailoverSession::close() {
  if (!dead_ && stream_) final_status_ = stream_->close();
  dead_ = true;
  return final_status_;
}

bool FailoverSession::ended() const { return dead_; }

}  // namespace mppi::client
