#pragma once
// Prometheus metrics of the control service (base units, `_seconds`, `_total`). The registry is
// exposed on /metrics by mppi-server; tests read it directly.
#include <grpcpp/support/status.h>
#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <memory>
#include <string>

namespace mppi::service {

/// "INVALID_ARGUMENT", "DATA_LOSS", ...: the name of a status code, for metric labels and logs
/// (the number for a code no service here returns).
std::string statusCodeName(grpc::StatusCode code);

class ServiceMetrics {
 public:
  explicit ServiceMetrics(const std::string& version);

  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }

  void observeSolve(const std::string& backend, double seconds);
  void observeControlLatency(double seconds);
  void countCommand(const std::string& status);
  void countDeadlineMiss();
  void countRejected(grpc::StatusCode code);
  /// One batch of the GPU with index `gpu` in the server's list (label gpu="0", ...).
  void observeGpuBatch(int gpu, int drones, double gpu_seconds);
  void observePrimitiveQuery(double seconds) { primitive_query_.Observe(seconds); }
  void countIdleClosed(int sessions) { idle_closed_.Increment(sessions); }
  void countRefusedConnection() { refused_connections_.Increment(); }
  void sessionStarted() { active_sessions_.Increment(); }
  void sessionEnded() { active_sessions_.Decrement(); }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Histogram>& solve_duration_;
  prometheus::Histogram& control_latency_;
  prometheus::Family<prometheus::Counter>& commands_;
  prometheus::Counter& deadline_misses_;
  prometheus::Family<prometheus::Counter>& rejected_;
  prometheus::Counter& idle_closed_;
  prometheus::Counter& refused_connections_;
  prometheus::Gauge& active_sessions_;
  prometheus::Family<prometheus::Histogram>& gpu_batch_duration_;
  prometheus::Family<prometheus::Histogram>& gpu_batch_size_;
  prometheus::Histogram& primitive_query_;
};

}  // namespace mppi::service
