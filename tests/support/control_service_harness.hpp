#pragma once
// A ControlService on loopback gRPC with its thread pools, CPU backend registry and metrics, as
// the service tests need it. Header-only: the including test links mppi::service and mppi::client.
#include <memory>
#include <string>

#include "client/control_client.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/control_service.hpp"
#include "tests/support/loopback_server.hpp"

namespace mppi::test {

struct ControlServiceHarness {
  explicit ControlServiceHarness(service::ServiceOptions options = {})
      : service(std::move(options), backends, executor, metrics),
        server(&service),
        channel(client::connect(server.address())) {}

  /// The sum over a metric family's series: counters, gauges and histogram sample counts.
  double metricSum(const std::string& family_name) const {
    double total = 0.0;
    for (const auto& family : metrics.registry()->Collect())
      if (family.name == family_name)
        for (const auto& m : family.metric)
          total += m.counter.value + m.gauge.value + static_cast<double>(m.histogram.sample_count);
    return total;
  }

  // Declared in the order they are built: the service uses the pools, registry and metrics.
  ThreadPool rollout_pool{2};
  ThreadPool executor{3};
  service::BackendRegistry backends{rollout_pool, "auto"};
  service::ServiceMetrics metrics{"test"};
  service::ControlService service;
  LoopbackServer server;
  std::shared_ptr<grpc::Channel> channel;
};

}  // namespace mppi::test
