#pragma once
// A typed C++ client for mppi.v1.ControlService: open a session, send states, receive commands
// with a timeout (a reader thread keeps the stream drained), close. Sessions, states and
// commands can be given as the model's types (core::State, core::MppiSettings, ...) and the
// proto messages stay reachable for everything else; with client/failsafe.hpp this is the one
// library a third-party C++ client links (mppi::client).
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include <string>
#include <vector>

#include "core/drone_model.hpp"
#include "core/mppi_settings.hpp"
#include "core/obstacle_cost.hpp"
#include "core/state.hpp"
#include "mppi/v1/control.grpc.pb.h"

namespace mppi::client {

/// A session in the model's types; sessionConfig() turns it into the first message.
struct SessionRequest {
  std::string preset = "thesis-sim";           ///< used when `model` is empty
  std::optional<core::DroneParameters> model;  ///< a drone given by its parameters
  core::MppiSettings settings;                 ///< the values of the settings named in `overrides`
  std::vector<std::string> overrides;          ///< settings sent; the rest keep the server's defaults
  std::vector<core::Vec3> waypoints;
  std::vector<core::Obstacle> obstacles;
  std::string backend;  ///< "" lets the server choose
  std::string client_name;
};
v1::SessionConfig sessionConfig(const SessionRequest& request);

/// A command in the model's types.
struct CommandReply {
  std::uint64_t sequence = 0;  ///< of the state it answers
  bool track_complete = false;
  core::Control control;     ///< collective thrust [N], body rates [rad/s]
  double valid_for_s = 0.0;  ///< after the state's stamp plus this, fly the failsafe
  double solve_s = 0.0;
  int next_waypoint = 0;
  int waypoints_passed = 0;
};
CommandReply commandReply(const v1::Command& command);

/// How a client proves itself and checks the server: TLS with the server's CA, optionally a
/// client certificate (mTLS) and a bearer token sent with every call. All empty: plaintext.
struct ChannelSecurity {
  std::string ca_pem;    ///< verifies the server; non-empty turns TLS on
  std::string cert_pem;  ///< client certificate chain (mTLS), with key_pem
  std::string key_pem;
  std::string token;  ///< "authorization: Bearer <token>" on every call (needs TLS)
  bool enabled() const { return !ca_pem.empty(); }
};

/// Reads the PEM files and the token file (its first line) named; throws std::runtime_error
/// naming a file that cannot be read, or a token without a CA (it would travel in the clear).
ChannelSecurity loadChannelSecurity(const std::string& ca_file, const std::string& cert_file,
                                    const std::string& key_file, const std::string& token_file);

/// A channel to the server, or to several behind one name (dns:///host:port resolving to many
/// addresses, ipv4:a:port,b:port): there, sessions are balanced round robin over the servers
/// whose gRPC health service answers SERVING (a plain host:port connects to one server). gRPC lets channels with the
/// same arguments share one TCP connection; `own_connection` gives this one its own (a fleet of drones on one host
/// would otherwise multiplex every control stream over a single HTTP/2 connection).
std::shared_ptr<grpc::Channel> connect(const std::string& address, bool own_connection = false,
                                       const ChannelSecurity& security = {});

/// Unary GetCapabilities with a deadline.
grpc::Status getCapabilities(grpc::Channel& channel, v1::GetCapabilitiesResponse* out,
                             std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));

class ControlStream {
 public:
  /// Opens a session and waits for its SessionAccepted (or the error status).
  static std::unique_ptr<ControlStream> open(const std::shared_ptr<grpc::Channel>& channel,
                                             const v1::SessionConfig& config, v1::SessionAccepted* accepted,
                                             grpc::Status* status,
                                             std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  ~ControlStream();
  ControlStream(const ControlStream&) = delete;
  ControlStream& operator=(const ControlStream&) = delete;

  /// Sends one state; false when the stream is broken.
  bool send(const v1::DroneState& state);
  bool send(const core::State& state, std::uint64_t sequence, std::int64_t stamp_ns);
  /// The next command, or nothing after `timeout` or when the stream ended.
  std::optional<v1::Command> receive(std::chrono::microseconds timeout);
  /// Sends a SessionUpdate (between a command and the next state) and waits for its
  /// SessionUpdated; nothing after `timeout` or when the session ended (close() says why).
  std::optional<v1::SessionUpdated> update(const v1::SessionUpdate& update, std::chrono::microseconds timeout);
  /// Half-closes, drains and returns the final status of the session.
  grpc::Status close();
  bool ended() const;

 private:
  ControlStream() = default;
  void readLoop();
  /// The next response of `kind` within `timeout`, dropping others queued before it.
  std::optional<v1::ControlResponse> next(v1::ControlResponse::ResponseCase kind, std::chrono::microseconds timeout);

  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::ControlRequest, v1::ControlResponse>> stream_;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::deque<v1::ControlResponse> inbox_;  ///< commands and update acknowledgements, in order
  bool ended_ = false;
  bool closed_ = false;
  grpc::Status final_status_;
};

}  // namespace mppi::client
