#include "server/mppi/waypoint_controller.hpp"

#include <algorithm>
#include <utility>

#include "server/mppi/linear_waypoint_reference.hpp"

namespace mppi {

SessionShape sessionShape(const core::MppiSettings& settings, const ControlTask& task) {
  return {settings.rollouts,
          {settings.horizon_steps, travellingWaypoints(static_cast<int>(task.waypoints.size())),
           static_cast<int>(task.obstacles.size())}};
}

ReferenceFactory linearReference() {
  return [](const core::State& start, const ControlTask& task, const core::MppiSettings& s) {
    return std::make_unique<LinearWaypointReference>(start.position, task.waypoints, s.reference_speed_m_s,
                                                     s.reference_max_lead_m);
  };
}

WaypointController::WaypointController(const core::DroneModel& model, const core::MppiSettings& settings,
                                       ControlTask task, std::unique_ptr<RolloutBackend> backend,
                                       ReferenceFactory make_reference)
    : task_(std::move(task)),
      backend_(std::move(backend)),
      optimizer_(model, settings, *backend_),
      progress_(task_.waypoints, settings.costs.waypoint.radius_m),
      make_reference_(std::move(make_reference)),
      reference_samples_(static_cast<size_t>(settings.horizon_steps)) {}

ControlStep WaypointController::update(const core::State& measured, double stamp_s) {
  const core::MppiSettings& s = optimizer_.settings();
  progress_.update(measured.position);
  if (!reference_) {
    reference_ = make_reference_(measured, task_, s);
  } else {
    const double elapsed = stamp_s - last_stamp_s_;
    // Stamps that go backwards or jump (a paused client) must not teleport the reference.
    const float dt = elapsed > 0.0 && elapsed < 0.1 ? static_cast<float>(elapsed) : s.step_s;
    reference_->holdAtWaypoint(progress_.next());
    reference_->advance(measured, dt);
  }
  last_stamp_s_ = stamp_s;
  reference_->sample(s.step_s, s.horizon_steps, reference_samples_.data());

  ControlStep step;
  const auto out = optimizer_.iterate(measured, reference_samples_.data(), task_.waypoints,
                                      progress_.next(), task_.obstacles);
  step.command = out.command;
  step.stats = out.stats;
  step.next_waypoint = progress_.next();
  step.waypoints_passed = progress_.passed();
  step.track_complete = progress_.complete();
  return step;
}

}  // namespace mppi
