#pragma once
// A typed C++ client for mppi.v1.ControlService: open a session, send states, receive commands
// with a timeout (a reader thread keeps the stream drained), close.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "mppi/v1/control.grpc.pb.h"

namespace mppi::client {

/// A channel to the server. gRPC lets channels with the same arguments share one TCP connection;
/// `own_connection` gives this one its own (a fleet of drones on one host would otherwise
/// multiplex every control stream over a single HTTP/2 connection).
std::shared_ptr<grpc::Channel> connect(const std::string& address, bool own_connection = false);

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
  /// The next command, or nothing after `timeout` or when the stream ended.
  std::optional<v1::Command> receive(std::chrono::microseconds timeout);
  /// Half-closes, drains and returns the final status of the session.
  grpc::Status close();
  bool ended() const;

 private:
  ControlStream() = default;
  void readLoop();

  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::ControlRequest, v1::ControlResponse>> stream_;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::deque<v1::ControlResponse> inbox_;
  bool ended_ = false;
  bool closed_ = false;
  grpc::Status final_status_;
};

}  // namespace mppi::client
