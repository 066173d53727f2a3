#include "server/service/control_service.hpp"

#include <utility>

#include "proto/wire/wire.hpp"
#include "server/service/control_session.hpp"

namespace mppi::service {

ControlService::ControlService(ServiceOptions options, BackendRegistry& backends, ThreadPool& executor,
                               ServiceMetrics& metrics)
    : options_(std::move(options)), backends_(backends), executor_(executor), metrics_(metrics) {}

std::string ControlService::nextSessionId() { return "s" + std::to_string(++session_counter_); }

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* ControlService::Control(
    grpc::CallbackServerContext* context) {
  return new ControlSession(*this, context);
}

grpc::ServerUnaryReactor* ControlService::GetCapabilities(grpc::CallbackServerContext* context,
                                                          const v1::GetCapabilitiesRequest* /*request*/,
                                                          v1::GetCapabilitiesResponse* response) {
  response->set_server_version(options_.version);
  for (const auto& p : core::dronePresets()) wire::toProto(p, response->add_presets());
  for (const auto& b : backends_.available()) response->add_backends(b);
  response->set_default_backend(backends_.defaultBackend());
  wire::toProto(options_.defaults, response->mutable_default_settings());
  response->set_max_rollouts(static_cast<int>(core::settingSpec("rollouts").max));
  response->set_max_horizon_steps(static_cast<int>(core::settingSpec("horizon_steps").max));
  response->set_max_waypoints(options_.limits.max_waypoints);
  response->set_max_obstacles(options_.limits.max_obstacles);
  response->set_cpu_threads(backends_.cpuThreads());
  response->set_device(backends_.deviceDescription());
  auto* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

}  // namespace mppi::service
