#pragma once
// One control session as a bidirectional-stream reactor. Lockstep: one read or one write is in
// flight at a time; a state is solved on the service's executor, then its command is written,
// then the next message is read. The stream's end (or an error status) ends the session.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "server/service/control_service.hpp"

namespace mppi::service {

/// Raw bytes on the stream (see ControlServiceBase): parsed into request_, response_ serialized.
class ControlSession final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  ControlSession(ControlService& service, grpc::CallbackServerContext* context);

  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnDone() override;
  void OnCancel() override {}

 private:
  void handleConfig(const v1::SessionConfig& config);
  void handleState(const v1::DroneState& state);
  void handleUpdate(const v1::SessionUpdate& update);
  void solve(core::State state, std::uint64_t sequence, std::int64_t stamp_ns, std::optional<double> latency_s);
  void reject(const grpc::Status& status);
  void finish(const grpc::Status& status);
  void write();      ///< serializes response_ and starts its write
  void startRead();  ///< the next message, unless the session has finished
  /// The idle timeout (Admission's thread): finishes the stream with a status that says so when it
  /// waits for a message (kClosed); kBusy while its step is being solved (not idle); kCannot
  /// otherwise, a write in flight (the stream is cancelled then).
  Admission::IdleReply closeIdle();

  ControlService& service_;
  grpc::CallbackServerContext* context_;
  std::uint64_t admission_id_ = 0;  ///< 0: not admitted (yet)
  std::string id_;
  std::string peer_;
  grpc::ByteBuffer in_;
  grpc::ByteBuffer out_;
  v1::ControlRequest request_;
  v1::ControlResponse response_;
  std::unique_ptr<WaypointController> controller_;
  core::DroneParameters drone_;
  std::string backend_name_;
  std::chrono::steady_clock::time_point state_received_;
  std::chrono::steady_clock::time_point write_started_;  ///< the last write's StartWrite
  std::chrono::steady_clock::time_point started_;        ///< when the config was accepted
  bool writing_command_ = false;
  bool bulk_ = false;  ///< more work than AdmissionLimits::bulk_work: solves at background priority
  std::uint64_t commands_ = 0;
  std::uint64_t deadline_misses_ = 0;
  /// Guards finished_ and reading_: the idle timeout may finish the stream from another thread,
  /// but only while a read is outstanding (gRPC allows a Finish then, never during a write).
  std::mutex finish_mutex_;
  bool reading_ = false;
  /// From a state's read until its command is written (the solve and its queue): the idle
  /// timeout leaves the session alone then (the client waits on the server).
  std::atomic<bool> solving_{false};
  bool finished_ = false;
};

}  // namespace mppi::service
