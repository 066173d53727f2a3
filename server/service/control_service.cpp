#include "server/service/control_service.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

#include "core/preset_settings.hpp"
#include "proto/wire/wire.hpp"
#include "server/service/control_session.hpp"
#include "server/service/log.hpp"

namespace mppi::service {

ControlService::ControlService(ServiceOptions options, BackendRegistry& backends, ThreadPool& executor,
                               ServiceMetrics& metrics)
    : options_(std::move(options)),
      backends_(backends),
      executor_(executor),
      metrics_(metrics),
      admission_(options_.admission) {
  if (options_.admission.idle_timeout_s <= 0.0) return;
  const auto period = std::chrono::duration<double>(std::clamp(options_.admission.idle_timeout_s / 4.0, 0.01, 1.0));
  reaper_ = std::thread([this, period] {
    std::unique_lock<std::mutex> lock(reaper_mutex_);
    while (!reaper_wake_.wait_for(lock, period, [this] { return stopping_; })) {
      const int closed = admission_.cancelIdle(Admission::Clock::now());
      if (closed > 0) {
        metrics_.countIdleClosed(closed);
        char timeout[32];
        std::snprintf(timeout, sizeof timeout, "%g", options_.admission.idle_timeout_s);  // "2", not "2.000000"
        logLine("closed " + std::to_string(closed) + " idle session(s): no state for " + timeout + " s");
      }
    }
  });
}

ControlService::~ControlService() {
  {
    std::lock_guard<std::mutex> lock(reaper_mutex_);
    stopping_ = true;
  }
  reaper_wake_.notify_all();
  if (reaper_.joinable()) reaper_.join();
}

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
  for (const auto& preset : core::dronePresets()) {
    core::MppiSettings s = options_.defaults;
    core::applyPresetSettings(preset.name, &s);
    wire::toProto(s, &(*response->mutable_preset_settings())[preset.name]);
  }
  response->set_max_rollouts(static_cast<int>(core::settingSpec("rollouts").max));
  response->set_max_horizon_steps(static_cast<int>(core::settingSpec("horizon_steps").max));
  response->set_max_waypoints(options_.limits.max_waypoints);
  response->set_max_obstacles(options_.limits.max_obstacles);
  response->set_cpu_threads(backends_.cpuThreads());
  response->set_device(backends_.deviceDescription());
  for (const std::string& d : backends_.devices()) response->add_devices(d);
  auto* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

}  // namespace mppi::service
