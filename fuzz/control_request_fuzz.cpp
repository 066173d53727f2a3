// libFuzzer target (issue 12): bytes -> two ControlRequests (a config, then a state) -> the
// service's validation -> one MPPI iteration on the CPU backend. Crashes, sanitizer reports and
// a non-finite command from validated input are findings.
//   input: [2 bytes little-endian: config length][config bytes][state bytes]
#include <google/protobuf/stubs/logging.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>

#include "mppi/v1/control.pb.h"
#include "server/mppi/cpu_rollout_backend.hpp"
#include "server/mppi/mppi_optimizer.hpp"
#include "server/mppi/thread_pool.hpp"
#include "server/mppi/waypoint_controller.hpp"
#include "server/service/request_validation.hpp"

using namespace mppi;

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  google::protobuf::SetLogHandler(nullptr);  // invalid UTF-8 in string fields is refused, not news
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t config_size = std::min<std::size_t>(size - 2, data[0] | (data[1] << 8));
  v1::ControlRequest config_msg, state_msg;
  if (!config_msg.ParseFromArray(data + 2, static_cast<int>(config_size))) return 0;
  if (!state_msg.ParseFromArray(data + 2 + config_size, static_cast<int>(size - 2 - config_size))) return 0;
  if (!config_msg.has_config() || !state_msg.has_state()) return 0;
  const service::RequestLimits limits;
  service::ParsedSession session;
  if (!service::parseSessionConfig(config_msg.config(), core::MppiSettings{}, limits, &session).ok()) return 0;
  core::State state;
  if (!service::parseDroneState(state_msg.state(), limits, &state).ok()) return 0;
  // Small problems keep the executions fast; the numbers, not the sizes, are under test here.
  session.settings.rollouts = std::min(session.settings.rollouts, 16);
  session.settings.horizon_steps = std::min(session.settings.horizon_steps, 10);
  if (session.task.waypoints.size() > 64) session.task.waypoints.resize(64);
  if (session.task.obstacles.size() > 16) session.task.obstacles.resize(16);
  static ThreadPool pool(1);
  WaypointController controller(core::makeDroneModel(session.drone), session.settings, std::move(session.task),
                                std::make_unique<CpuRolloutBackend>(pool));
  ControlStep step;
  try {
    step = controller.update(state, 0.0);
  } catch (const NonFinitePlan&) {
    return 0;  // the session ends with INTERNAL: never sent as a command
  }
  {
    const core::Control& u = step.command;
    if (!std::isfinite(u.thrust) || !std::isfinite(u.body_rate.x) || !std::isfinite(u.body_rate.y) ||
        !std::isfinite(u.body_rate.z))
      std::abort();  // a validated session must never get a non-finite command marked OK
  }
  return 0;
}
