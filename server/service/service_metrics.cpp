#include "server/service/service_metrics.hpp"

namespace mppi::service {
namespace {

// 20 us .. ~40 ms: spans a GPU iteration up to a badly overloaded CPU one.
prometheus::Histogram::BucketBoundaries latencyBuckets() {
  return {20e-6, 50e-6, 100e-6, 200e-6, 500e-6, 1e-3, 2e-3, 3e-3, 5e-3, 7.5e-3, 10e-3, 20e-3, 40e-3};
}

// 1 us .. 40 ms: the host's hand-offs (a queue, a write) are microseconds when all is well.
prometheus::Histogram::BucketBoundaries stageBuckets() {
  return {1e-6, 2e-6, 5e-6, 10e-6, 20e-6, 50e-6, 100e-6, 200e-6, 500e-6, 1e-3, 2e-3, 5e-3, 10e-3, 40e-3};
}

}  // namespace

ServiceMetrics::ServiceMetrics(const std::string& version)
    : registry_(std::make_shared<prometheus::Registry>()),
      solve_duration_(prometheus::BuildHistogram()
                          .Name("mppi_solve_duration_seconds")
                          .Help("Time spent in one MPPI iteration, per backend")
                          .Register(*registry_)),
      control_latency_(prometheus::BuildHistogram()
                           .Name("mppi_control_latency_seconds")
                           .Help("Server-side time from a state arriving to its command being written")
                           .Register(*registry_)
                           .Add({}, latencyBuckets())),
      commands_(
          prometheus::BuildCounter().Name("mppi_commands_total").Help("Commands sent, by status").Register(*registry_)),
      deadline_misses_(prometheus::BuildCounter()
                           .Name("mppi_deadline_misses_total")
                           .Help("Iterations that took longer than the control period")
                           .Register(*registry_)
                           .Add({})),
      rejected_(prometheus::BuildCounter()
                    .Name("mppi_rejected_requests_total")
                    .Help("Requests rejected at the boundary, by gRPC status code")
                    .Register(*registry_)),
      idle_closed_(prometheus::BuildCounter()
                       .Name("mppi_sessions_closed_idle_total")
                       .Help("Sessions cancelled for sending no state within the idle timeout")
                       .Register(*registry_)
                       .Add({})),
      refused_connections_(prometheus::BuildCounter()
                               .Name("mppi_connections_refused_total")
                               .Help("Connections closed on arrival because the descriptor limit was reached")
                               .Register(*registry_)
                               .Add({})),
      active_sessions_(prometheus::BuildGauge()
                           .Name("mppi_active_sessions")
                           .Help("Control sessions currently open")
                           .Register(*registry_)
                           .Add({})),
      primitive_index_stale_(
          prometheus::BuildGauge()
              .Name("mppi_primitive_index_stale")
              .Help("1 while the primitive database's last check failed to load (a torn or unflyable "
                    "row, a file gone): queries answer from the last good copy, "
                    "GetPrimitiveStats.index_error says why")
              .Register(*registry_)
              .Add({})),
      gpu_batch_duration_(prometheus::BuildHistogram()
                              .Name("mppi_gpu_batch_duration_seconds")
                              .Help("Device time of one batched GPU launch (all drones of the batch), by GPU")
                              .Register(*registry_)),
      gpu_batch_size_(prometheus::BuildHistogram()
                          .Name("mppi_gpu_batch_drones")
                          .Help("Drones per batched GPU launch, by GPU")
                          .Register(*registry_)),
      primitive_query_(
          prometheus::BuildHistogram()
              .Name("mppi_primitive_query_duration_seconds")
              .Help("Time to answer one primitive query (Alg. 6) from the in-memory index")
              .Register(*registry_)
              .Add({}, prometheus::Histogram::BucketBoundaries{5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 5e-3})),
      mission_preparation_(prometheus::BuildHistogram()
                               .Name("mppi_mission_preparation_seconds")
                               .Help("Time to solve and load one mission's own primitives (PrepareMission), by outcome")
                               .Register(*registry_)),
      executor_queue_(prometheus::BuildHistogram()
                          .Name("mppi_executor_queue_seconds")
                          .Help("From a state being read to its solve starting on a session executor thread")
                          .Register(*registry_)
                          .Add({}, stageBuckets())),
      command_write_(prometheus::BuildHistogram()
                         .Name("mppi_command_write_seconds")
                         .Help("From a command's write being started to gRPC reporting it written")
                         .Register(*registry_)
                         .Add({}, stageBuckets())),
      gpu_batch_host_(prometheus::BuildHistogram()
                          .Name("mppi_gpu_batch_host_seconds")
                          .Help("Host wall time of one GPU batch (copies, launch, wait for the result), by GPU")
                          .Register(*registry_)),
      gpu_batch_wait_(prometheus::BuildHistogram()
                          .Name("mppi_gpu_batch_wait_seconds")
                          .Help("Per drone: from its iteration being submitted to its GPU batch starting, by GPU")
                          .Register(*registry_)) {
  prometheus::BuildGauge()
      .Name("mppi_build_info")
      .Help("Build information; the value is always 1")
      .Register(*registry_)
      .Add({{"version", version}})
      .Set(1.0);
}

void ServiceMetrics::observeSolve(const std::string& backend, double seconds) {
  prometheus::Histogram* series = nullptr;
  {
    std::lock_guard<std::mutex> lock(series_mutex_);
    auto [it, added] = solve_series_.try_emplace(backend, nullptr);
    if (added) it->second = &solve_duration_.Add({{"backend", backend}}, latencyBuckets());
    series = it->second;
  }
  series->Observe(seconds);
}

void ServiceMetrics::observeGpuBatch(int gpu, const BatchTiming& batch) {
  GpuSeries series{};
  {
    std::lock_guard<std::mutex> lock(series_mutex_);
    auto [it, added] = gpu_series_.try_emplace(gpu, GpuSeries{});
    if (added) {
      const prometheus::Labels labels{{"gpu", std::to_string(gpu)}};
      it->second = {&gpu_batch_duration_.Add(labels, latencyBuckets()),
                    &gpu_batch_size_.Add(labels, prometheus::Histogram::BucketBoundaries{1, 2, 4, 8, 16, 32, 64, 128,
                                                                                         256, 512, 1024, 2048}),
                    &gpu_batch_host_.Add(labels, latencyBuckets()), &gpu_batch_wait_.Add(labels, stageBuckets())};
    }
    series = it->second;
  }
  series.duration->Observe(batch.gpu_s);
  series.drones->Observe(batch.drones);
  series.host->Observe(batch.host_s);
  for (const double w : batch.waited_s) series.wait->Observe(w);
}

void ServiceMetrics::observeMissionPreparation(bool prepared, double seconds) {
  // 0.1 s (found stored) .. 10 min (64 waypoints on a busy core)
  mission_preparation_
      .Add({{"outcome", prepared ? "prepared" : "failed"}},
           prometheus::Histogram::BucketBoundaries{0.1, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 600})
      .Observe(seconds);
}

void ServiceMetrics::observeControlLatency(double seconds) { control_latency_.Observe(seconds); }

void ServiceMetrics::countCommand(const std::string& status) { commands_.Add({{"status", status}}).Increment(); }

void ServiceMetrics::countDeadlineMiss() { deadline_misses_.Increment(); }

void ServiceMetrics::countRejected(grpc::StatusCode code) {
  rejected_.Add({{"code", statusCodeName(code)}}).Increment();
}

std::string ServiceMetrics::catalogMarkdown() {
  // One sample in every family, through the same calls the server makes: the catalog cannot
  // drift from what is registered. The label values are placeholders; the names are real.
  ServiceMetrics m("catalog");
  m.observeSolve("cpu", 0.0);
  m.observeControlLatency(0.0);
  m.countCommand("ok");
  m.countRejected(grpc::StatusCode::INVALID_ARGUMENT);
  BatchTiming batch;
  batch.waited_s = {0.0};
  m.observeGpuBatch(0, batch);
  m.observeMissionPreparation(true, 0.0);
  std::string table = "| metric | type | labels | meaning |\n| --- | --- | --- | --- |\n";
  for (const auto& family : m.registry()->Collect()) {
    if (family.name.rfind("mppi_", 0) != 0) continue;  // the exposer's own series are prometheus-cpp's
    const char* type = family.type == prometheus::MetricType::Counter     ? "counter"
                       : family.type == prometheus::MetricType::Gauge     ? "gauge"
                       : family.type == prometheus::MetricType::Histogram ? "histogram"
                                                                           : "other";
    std::string labels;
    if (!family.metric.empty())
      for (const auto& label : family.metric.front().label) labels += (labels.empty() ? "" : ", ") + label.name;
    table += "| " + family.name + " | " + type + " | " + (labels.empty() ? "-" : labels) + " | " + family.help + " |\n";
  }
  return table;
}

std::string statusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::CANCELLED:  // the log said "code=1"
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    default:
      return std::to_string(static_cast<int>(code));
  }
}

}  // namespace mppi::service
