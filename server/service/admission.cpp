#include "server/service/admission.hpp"

#include <cstdio>
#include <utility>

namespace mppi::service {

double sessionWork(int rollouts, int horizon_steps, int obstacles) {
  return static_cast<double>(rollouts) * static_cast<double>(horizon_steps) * (1.0 + static_cast<double>(obstacles));
}

std::string peerHost(const std::string& peer) {
  const size_t colon = peer.rfind(':');
  const size_t scheme = peer.find(':');
  if (colon == std::string::npos || colon == scheme) return peer;  // no port (e.g. "unix:/path")
  return peer.substr(0, colon);
}

namespace {
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}
grpc::Status exhausted(const std::string& message) { return {grpc::StatusCode::RESOURCE_EXHAUSTED, message}; }
}  // namespace

grpc::Status Admission::open(const std::string& peer, grpc::CallbackServerContext* context, CloseIdle close_idle,
                             std::uint64_t* id) {
  const std::string host = peerHost(peer);
  std::lock_guard<std::mutex> lock(mutex_);
  if (limits_.max_sessions > 0 && static_cast<int>(sessions_.size()) >= limits_.max_sessions)
    return exhausted("max_sessions: the server runs its limit of " + std::to_string(limits_.max_sessions) +
                     " sessions");
  const auto peer_count = per_peer_.find(host);
  if (limits_.max_sessions_per_peer > 0 && peer_count != per_peer_.end() &&
      peer_count->second >= limits_.max_sessions_per_peer)
    return exhausted("max_sessions_per_peer: " + host + " already runs " + std::to_string(peer_count->second) +
                     " sessions");
  *id = ++next_id_;
  sessions_[*id] = {host, 0.0, Clock::now(), context, std::move(close_idle), false};
  ++per_peer_[host];
  return grpc::Status::OK;
}

grpc::Status Admission::admitWork(std::uint64_t id, double work) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) return {grpc::StatusCode::INTERNAL, "admission: the stream was not registered"};
  if (limits_.max_work_per_session > 0.0 && work > limits_.max_work_per_session)
    return exhausted("max_work_per_session: K * N * (1 + obstacles) = " + number(work) +
                     " is over the server's limit of " + number(limits_.max_work_per_session) +
                     " (lower rollouts, horizon_steps or obstacles)");
  const double others = total_work_ - it->second.work;
  if (limits_.max_total_work > 0.0 && others + work > limits_.max_total_work)
    return exhausted("max_total_work: the admitted sessions use " + number(others) + " of " +
                     number(limits_.max_total_work) + "; this one needs " + number(work));
  total_work_ = others + work;
  it->second.work = work;
  it->second.last_activity = Clock::now();
  return grpc::Status::OK;
}

void Admission::touch(std::uint64_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = sessions_.find(id);
  if (it != sessions_.end()) it->second.last_activity = Clock::now();
}

void Admission::release(std::uint64_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  total_work_ -= it->second.work;
  if (--per_peer_[it->second.peer] <= 0) per_peer_.erase(it->second.peer);
  sessions_.erase(it);
  if (sessions_.empty()) total_work_ = 0.0;  // no drift from summing doubles
}

int Admission::cancelIdle(Clock::time_point now) {
  if (limits_.idle_timeout_s <= 0.0) return 0;
  const auto timeout = std::chrono::duration<double>(limits_.idle_timeout_s);
  int cancelled = 0;
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [id, e] : sessions_) {
    if (e.cancelled || now - e.last_activity <= timeout) continue;
    // Under the mutex: release() (from OnDone, before the stream is gone) waits for it.
    const IdleReply reply = e.close_idle ? e.close_idle() : IdleReply::kCannot;
    if (reply == IdleReply::kBusy) {  // a solve longer than the timeout cancelled a busy session
      e.last_activity = now;
      continue;
    }
    if (reply == IdleReply::kCannot) e.context->TryCancel();
    e.cancelled = true;
    ++cancelled;
  }
  return cancelled;
}

int Admission::sessions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(sessions_.size());
}

double Admission::totalWork() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_work_;
}

}  // namespace mppi::service
