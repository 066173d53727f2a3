#pragma once
// The mppi.v1.ControlService on gRPC's callback API: one reactor per control session, unary
// GetCapabilities. Sessions solve on a shared executor so gRPC's own threads never block.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "core/mppi_settings.hpp"
#include "core/version.hpp"
#include "mppi/v1/control.grpc.pb.h"
#include "server/mppi/primitive_source.hpp"
#include "server/mppi/thread_pool.hpp"
#include "server/service/admission.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/request_validation.hpp"
#include "server/service/service_metrics.hpp"

namespace mppi::service {

struct ServiceOptions {
  core::MppiSettings defaults;  ///< settings for every field a session leaves unset
  RequestLimits limits;
  AdmissionLimits admission;
  std::string version = kVersion;
  /// Maps gRPC's peer string to the client's address (PlaintextListener::peerName); identity
  /// when unset.
  std::function<std::string(const std::string&)> peer_name;
};

/// Control is registered raw (bytes in, bytes out): the session parses each message itself, so
/// a truncated or garbage ControlRequest is an INVALID_ARGUMENT naming it. With the typed API a
/// message that fails to parse reaches the reactor exactly like the client's half-close, and the
/// stream ended OK, unlogged (issue 12, finding 8).
using ControlServiceBase = v1::ControlService::WithRawCallbackMethod_Control<
    v1::ControlService::WithCallbackMethod_GetCapabilities<v1::ControlService::Service>>;

class ControlService final : public ControlServiceBase {
 public:
  ControlService(ServiceOptions options, BackendRegistry& backends, ThreadPool& executor, ServiceMetrics& metrics);
  ~ControlService() override;
  ControlService(const ControlService&) = delete;
  ControlService& operator=(const ControlService&) = delete;

  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Control(grpc::CallbackServerContext* context) override;
  grpc::ServerUnaryReactor* GetCapabilities(grpc::CallbackServerContext* context,
                                            const v1::GetCapabilitiesRequest* request,
                                            v1::GetCapabilitiesResponse* response) override;

  const ServiceOptions& options() const { return options_; }
  /// Primitives for sessions with reference = primitive (null: none; they fly the fallback).
  /// Set before the server starts; must outlive the service.
  void setPrimitiveSource(const PrimitiveSource* source) { primitives_ = source; }
  const PrimitiveSource* primitiveSource() const { return primitives_; }
  BackendRegistry& backends() { return backends_; }
  ThreadPool& executor() { return executor_; }
  /// Where bulk sessions solve (AdmissionLimits::bulk_work): a background pool when given.
  ThreadPool& bulkExecutor() { return bulk_executor_ ? *bulk_executor_ : executor_; }
  void setBulkExecutor(ThreadPool* executor) { bulk_executor_ = executor; }
  ServiceMetrics& metrics() { return metrics_; }
  Admission& admission() { return admission_; }
  std::string nextSessionId();
  std::string peerName(const std::string& grpc_peer) const {
    return options_.peer_name ? options_.peer_name(grpc_peer) : grpc_peer;
  }

 private:
  ServiceOptions options_;
  BackendRegistry& backends_;
  ThreadPool& executor_;
  ThreadPool* bulk_executor_ = nullptr;
  ServiceMetrics& metrics_;
  std::atomic<unsigned long long> session_counter_{0};
  const PrimitiveSource* primitives_ = nullptr;
  Admission admission_;
  // Closes idle sessions: wakes every idle_timeout / 4 (at most 1 s, at least 10 ms).
  std::mutex reaper_mutex_;
  std::condition_variable reaper_wake_;
  bool stopping_ = false;
  std::thread reaper_;
};

}  // namespace mppi::service
