#include "client/control_client.hpp"

#include <stdexcept>

#include "core/text_file.hpp"
#include "proto/wire/wire.hpp"

namespace mppi::client {

v1::SessionConfig sessionConfig(const SessionRequest& r) {
  v1::SessionConfig config;
  if (r.model)
    wire::toProto(*r.model, config.mutable_model());
  else
    config.set_preset(r.preset);
  wire::toProto(r.settings, r.overrides, config.mutable_settings());
  for (const core::Vec3& w : r.waypoints) wire::toProto(w, config.add_waypoints_m());
  for (const core::Obstacle& o : r.obstacles) wire::addObstacle(o, &config);
  config.set_backend(r.backend);
  config.set_client_name(r.client_name);
  return config;
}

CommandReply commandReply(const v1::Command& c) {
  CommandReply r;
  r.sequence = c.sequence();
  r.track_complete = c.status() == v1::COMMAND_STATUS_TRACK_COMPLETE;
  r.control = wire::commandControl(c);
  r.valid_for_s = c.valid_for_s();
  r.solve_s = c.solve_duration_s();
  r.next_waypoint = static_cast<int>(c.next_waypoint());
  r.waypoints_passed = static_cast<int>(c.waypoints_passed());
  return r;
}

ChannelSecurity loadChannelSecurity(const std::string& ca_file, const std::string& cert_file,
                                    const std::string& key_file, const std::string& token_file) {
  ChannelSecurity s;
  if (!ca_file.empty()) s.ca_pem = core::readTextFile(ca_file, "--tls-ca");
  if (cert_file.empty() != key_file.empty()) throw std::runtime_error("--tls-cert and --tls-key go together");
  if (!cert_file.empty()) {
    s.cert_pem = core::readTextFile(cert_file, "--tls-cert");
    s.key_pem = core::readTextFile(key_file, "--tls-key");
  }
  if (!token_file.empty()) s.token = core::readFirstLine(token_file, "--token-file");
  if ((!s.cert_pem.empty() || !s.token.empty()) && s.ca_pem.empty())
    throw std::runtime_error("a client certificate or token needs TLS: give --tls-ca");
  return s;
}

std::shared_ptr<grpc::Channel> connect(const std::string& address, bool own_connection,
                                       const ChannelSecurity& security) {
  grpc::ChannelArguments args;
  // Control traffic is latency critical and tiny: never batch writes.
  args.SetInt(GRPC_ARG_MINIMAL_STACK, 0);
  if (own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  // A name that may resolve to several servers (dns:///..., ipv4:a:p,b:p) balances new sessions
  // over those whose health service says SERVING, so a dead or draining server gets none
  // (FailoverSession reopens a broken one there). A single host:port keeps gRPC's pick_first
  // without health checks: there, a refused health call (a wrong token) would read as
  // "unreachable" instead of the server's UNAUTHENTICATED.
  const bool balanced = address.find(',') != std::string::npos || address.rfind("dns:", 0) == 0;
  if (balanced)
    args.SetServiceConfigJSON(
        R"({"loadBalancingConfig": [{"round_robin": {}}], "healthCheckConfig": {"serviceName": ""}})");
  if (!security.enabled()) return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = security.ca_pem;
  ssl.pem_cert_chain = security.cert_pem;
  ssl.pem_private_key = security.key_pem;
  std::shared_ptr<grpc::ChannelCredentials> creds = grpc::SslCredentials(ssl);
  if (!security.token.empty())
    creds = grpc::CompositeChannelCredentials(creds, grpc::AccessTokenCredentials(security.token));
  return grpc::CreateCustomChannel(address, creds, args);
}

grpc::Status getCapabilities(grpc::Channel& channel, v1::GetCapabilitiesResponse* out,
                             std::chrono::milliseconds timeout) {
  auto stub = v1::ControlService::NewStub(std::shared_ptr<grpc::Channel>(&channel, [](grpc::Channel*) {}));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + timeout);
  return stub->GetCapabilities(&ctx, v1::GetCapabilitiesRequest{}, out);
}

std::unique_ptr<ControlStream> ControlStream::open(const std::shared_ptr<grpc::Channel>& channel,
                                                   const v1::SessionConfig& config, v1::SessionAccepted* accepted,
                                                   grpc::Status* status, std::chrono::milliseconds timeout) {
  if (!channel->WaitForConnected(std::chrono::system_clock::now() + timeout)) {
    *status = {grpc::StatusCode::UNAVAILABLE,
               "server not reachable (no connection within " + std::to_string(timeout.count()) + " ms)"};
    return nullptr;
  }
  std::unique_ptr<ControlStream> s(new ControlStream());
  auto stub = v1::ControlService::NewStub(channel);
  s->stream_ = stub->Control(&s->context_);
  v1::ControlRequest request;
  *request.mutable_config() = config;
  s->stream_->Write(request);  // a failed write shows up as the status read below
  v1::ControlResponse response;
  if (!s->stream_->Read(&response) || !response.has_accepted()) {
    s->stream_->WritesDone();
    *status = s->stream_->Finish();
    if (status->ok()) *status = {grpc::StatusCode::INTERNAL, "session ended without SessionAccepted"};
    s->closed_ = true;
    return nullptr;
  }
  if (accepted != nullptr) *accepted = response.accepted();
  *status = grpc::Status::OK;
  s->reader_ = std::thread([p = s.get()] { p->readLoop(); });
  return s;
}

void ControlStream::readLoop() {
  v1::ControlResponse response;
  while (stream_->Read(&response)) {
    std::lock_guard<std::mutex> lock(mutex_);
    inbox_.push_back(std::move(response));
    arrived_.notify_one();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ended_ = true;
  arrived_.notify_all();
}

bool ControlStream::send(const v1::DroneState& state) {
  v1::ControlRequest request;
  *request.mutable_state() = state;
  return stream_->Write(request);
}

bool ControlStream::send(const core::State& state, std::uint64_t sequence, std::int64_t stamp_ns) {
  return send(wire::stateMessage(state, sequence, stamp_ns));
}

std::optional<v1::ControlResponse> ControlStream::next(v1::ControlResponse::ResponseCase kind,
                                                       std::chrono::microseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (!arrived_.wait_until(lock, deadline, [this] { return !inbox_.empty() || ended_; })) return std::nullopt;
    if (inbox_.empty()) return std::nullopt;  // ended
    v1::ControlResponse r = std::move(inbox_.front());
    inbox_.pop_front();
    if (r.response_case() == kind) return r;
  }
}

std::optional<v1::Command> ControlStream::receive(std::chrono::microseconds timeout) {
  auto r = next(v1::ControlResponse::kCommand, timeout);
  if (!r) return std::nullopt;
  return std::move(*r->mutable_command());
}

std::optional<v1::SessionUpdated> ControlStream::update(const v1::SessionUpdate& update,
                                                        std::chrono::microseconds timeout) {
  v1::ControlRequest request;
  *request.mutable_update() = update;
  if (!stream_->Write(request)) return std::nullopt;
  // Commands still queued before the acknowledgement answer states of the old task: dropped.
  auto r = next(v1::ControlResponse::kUpdated, timeout);
  if (!r) return std::nullopt;
  return std::move(*r->mutable_updated());
}

bool ControlStream::ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ended_;
}

grpc::Status ControlStream::close() {
  if (closed_) return final_status_;
  closed_ = true;
  stream_->WritesDone();
  if (reader_.joinable()) reader_.join();
  final_status_ = stream_->Finish();
  return final_status_;
}

ControlStream::~ControlStream() {
  if (!closed_) {
    context_.TryCancel();
    if (reader_.joinable()) reader_.join();
    stream_->Finish();
  }
}

}  // namespace mppi::client
