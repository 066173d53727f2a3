#pragma once
// Prometheus metrics of the control service (base units, `_seconds`, `_total`). The registry is
// exposed on /metrics by mppi-server; tests read it directly.
#include <grpcpp/support/status.h>
#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "server/mppi/cuda_batch_runner.hpp"

namespace mppi::service {

/// "INVALID_ARGUMENT", "DATA_LOSS", ...: the name of a status code, for metric labels and logs
/// (the number for a code no service here returns).
std::string statusCodeName(grpc::StatusCode code);

class ServiceMetrics {
 public:
  explicit ServiceMetrics(const std::string& version);

  /// Every metric the server can export, as a markdown table (name, type, labels, help), for
  /// `mppi-server --print-metrics` and the check that dashboards and rules name real metrics.
  /// A family appears on /metrics only once it has a sample (e.g. GPU series on a CPU server).
  static std::string catalogMarkdown();

  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }

  void observeSolve(const std::string& backend, double seconds);
  void observeControlLatency(double seconds);
  /// Where a step's server time goes besides the solve (docs/fleet.md): from the state's read to
  /// its solve starting on an executor thread, and from the command's write to gRPC's write done.
  void observeExecutorQueue(double seconds) { executor_queue_.Observe(seconds); }
  void observeCommandWrite(double seconds) { command_write_.Observe(seconds); }
  void countCommand(const std::string& status);
  void countDeadlineMiss();
  void countRejected(grpc::StatusCode code);
  /// One batch of the GPU with index `gpu` in the server's list (label gpu="0", ...): its size,
  /// device time, host time and every drone's wait for it.
  void observeGpuBatch(int gpu, const BatchTiming& batch);
  void observePrimitiveQuery(double seconds) { primitive_query_.Observe(seconds); }
  /// One PrepareMission answered: `prepared` (every triplet stored or found) or not, and its
  /// solve-and-load time.
  void observeMissionPreparation(bool prepared, double seconds);
  void countIdleClosed(int sessions) { idle_closed_.Increment(sessions); }
  void countRefusedConnection() { refused_connections_.Increment(); }
  void sessionStarted() { active_sessions_.Increment(); }
  void sessionEnded() { active_sessions_.Decrement(); }
  /// Whether the primitive database's last check failed to load (queries use the last good copy).
  void setPrimitiveIndexStale(bool stale) { primitive_index_stale_.Set(stale ? 1.0 : 0.0); }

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
  prometheus::Gauge& primitive_index_stale_;
  prometheus::Family<prometheus::Histogram>& gpu_batch_duration_;
  prometheus::Family<prometheus::Histogram>& gpu_batch_size_;
  prometheus::Histogram& primitive_query_;
  prometheus::Family<prometheus::Histogram>& mission_preparation_;
  prometheus::Histogram& executor_queue_;
  prometheus::Histogram& command_write_;
  prometheus::Family<prometheus::Histogram>& gpu_batch_host_;
  prometheus::Family<prometheus::Histogram>& gpu_batch_wait_;

  /// A GPU's series, looked up once (Family::Add builds its labels and buckets on every call).
  struct GpuSeries {
    prometheus::Histogram *duration, *drones, *host, *wait;
  };
  std::mutex series_mutex_;
  std::map<int, GpuSeries> gpu_series_;
  std::map<std::string, prometheus::Histogram*> solve_series_;
};

}  // namespace mppi::service
