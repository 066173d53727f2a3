#include "server/mppi/waypoint_controller.hpp"

#include <algorithm>
#include <utility>

#include "server/mppi/course_flight_reference.hpp"
#include "server/mppi/linear_waypoint_reference.hpp"
#include "server/mppi/primitive_waypoint_reference.hpp"

namespace mppi {

SessionShape sessionShape(const core::MppiSettings& settings, const ControlTask& task) {
  return {settings.rollouts,
          {settings.horizon_steps, travellingWaypoints(static_cast<int>(task.waypoints.size())),
           static_cast<int>(task.obstacles.size())}};
}

namespace {

/// The linear reference's acceleration limit and leg timing; its arcs pass the waypoints at half
/// d_w, inside the neighbourhood with room for the tracking error.
SpeedLimits linearLimits(const core::MppiSettings& s, const core::State& start) {
  return {s.reference_max_accel_m_s2, 0.5f * s.costs.waypoint.radius_m, core::norm(start.velocity),
          s.reference_pair_time_s};
}

std::unique_ptr<LinearWaypointReference> makeLinear(const core::State& start, const ControlTask& task,
                                                    const core::MppiSettings& s) {
  return std::make_unique<LinearWaypointReference>(start.position, task.waypoints, s.reference_speed_m_s,
                                                   s.reference_max_lead_m, linearLimits(s, start));
}

}  // namespace

ReferenceFactory linearReference() { return makeLinear; }

ReferenceFactory linearFallbackReference() {
  return [](const core::State& start, const ControlTask& task, const core::MppiSettings& s) {
    auto r = makeLinear(start, task, s);
    r->reportAsFallback();
    return r;
  };
}

ReferenceFactory primitiveReference(const PrimitiveSource& source, std::string model) {
  return [&source, model = std::move(model)](const core::State& start, const ControlTask& task,
                                             const core::MppiSettings& s) -> std::unique_ptr<ReferenceTrajectory> {
    const auto primitives = [&source, model, task, s](const core::State& from, int first_waypoint) {
      const std::vector<core::Vec3> rest(task.waypoints.begin() + first_waypoint, task.waypoints.end());
      return std::make_unique<PrimitiveWaypointReference>(from, rest, source, model, s.reference_speed_m_s,
                                                          s.reference_max_lead_m, linearLimits(s, from));
    };
    // A prepared mission's own flight, where there is one solved for this d_w and the drone is at
    // its start (course_flight_reference.hpp); the primitives otherwise, and after a miss.
    if (s.course_flight_time_scale > 0.0f) {
      auto flight = source.findCourseFlight(model, task.waypoints, task.obstacles,
                                            core::courseTolerance(s.costs.waypoint.radius_m) + 1e-4);
      if (flight && flight->waypoint_times_s.size() == task.waypoints.size() &&
          CourseFlightReference::fits(*flight, start))
        return std::make_unique<CourseFlightReference>(std::move(*flight), task.waypoints, s.course_flight_time_scale,
                                                       primitives);
    }
    return primitives(start, 0);
  };
}

WaypointController::WaypointController(const core::DroneModel& model, const core::MppiSettings& settings,
                                       ControlTask task, std::unique_ptr<RolloutBackend> backend,
                                       ReferenceFactory make_reference)
    : task_(std::move(task)),
      backend_(std::move(backend)),
      optimizer_(model, settings, *backend_),
      progress_(task_.waypoints, core::controllerPassRadius(settings.costs.waypoint.radius_m)),
      make_reference_(std::move(make_reference)),
      reference_samples_(static_cast<size_t>(settings.horizon_steps)) {}

ControlStep WaypointController::update(const core::State& measured_now, double stamp_s,
                                       std::optional<double> command_latency_s) {
  const core::MppiSettings& s = optimizer_.settings();
  // With delay compensation everything below sees the state the drone will be in when this
  // step's command takes effect, as if measured then (thesis 5.4).
  if (command_latency_s) delay_.reportLatency(*command_latency_s);
  const bool predict = s.delay_compensation == core::DelayCompensation::kPredict;
  const core::State measured =
      predict ? delay_.predict(optimizer_.model(), measured_now, stamp_s, s.control_period_s, s.step_s) : measured_now;
  progress_.update(measured.position);
  if (!reference_) {
    // Through the waypoints still to fly (all of them at the start; fewer after changeTask).
    reference_first_ = std::min(progress_.next(), static_cast<int>(task_.waypoints.size()) - 1);
    ControlTask ahead{{task_.waypoints.begin() + reference_first_, task_.waypoints.end()}, task_.obstacles};
    reference_ = make_reference_(measured, ahead, s);
  } else {
    const double elapsed = stamp_s - last_stamp_s_;
    // Stamps that go backwards or jump (a paused client) must not teleport the reference.
    const float dt = elapsed > 0.0 && elapsed < 0.1 ? static_cast<float>(elapsed) : s.control_period_s;
    reference_->holdAtWaypoint(progress_.next() - reference_first_);
    reference_->advance(measured, dt);
  }
  last_stamp_s_ = stamp_s;
  reference_->sample(s.step_s, s.horizon_steps, reference_samples_.data());

  // Along a primitive, or the course's own time-optimal flight, the reference term takes the c^pi
  // weights (Eq. 4.4 with rho_pi).
  ControlStep step;
  step.reference = reference_->status();
  const bool on_primitive = step.reference.kind == ReferenceStatus::Kind::kPrimitive ||
                            step.reference.kind == ReferenceStatus::Kind::kCourseFlight;
  const auto out =
      optimizer_.iterate(measured, reference_samples_.data(), on_primitive ? s.costs.primitive : s.costs.tracking,
                         reference_->startStateTarget(), task_.waypoints, progress_.next(), task_.obstacles);
  // Alg. 2 line 17: the shifted-in tail from the primitive's stored inputs at the matching time
  // (the next iteration starts one control period later).
  if (s.input_init == core::InputInit::kPrimitive) {
    const int n = s.horizon_steps;
    for (int j = n - optimizer_.repeatedTail(); j < n; ++j)
      if (const auto u = reference_->inputAhead(s.control_period_s + s.step_s * static_cast<float>(j)))
        optimizer_.overwriteNominal(j, *u);
  }
  step.command = out.command;
  delay_.commandSent(stamp_s, out.command);
  step.stats = out.stats;
  core::State reference_now;
  reference_->sample(0.0f, 1, &reference_now);  // at t + 0 * step
  step.reference_position = reference_now.position;
  step.next_waypoint = progress_.next();
  step.waypoints_passed = progress_.passed();
  step.track_complete = progress_.complete();
  return step;
}

void WaypointController::changeTask(std::optional<std::vector<core::Vec3>> remaining,
                                    std::optional<std::vector<core::Obstacle>> obstacles,
                                    std::optional<float> reference_speed_m_s) {
  const int passed = progress_.passed();
  if (remaining) {
    task_.waypoints.resize(static_cast<size_t>(passed));
    task_.waypoints.insert(task_.waypoints.end(), remaining->begin(), remaining->end());
    progress_ = core::WaypointProgress(
        task_.waypoints, core::controllerPassRadius(optimizer_.settings().costs.waypoint.radius_m), passed);
  }
  if (obstacles) task_.obstacles = std::move(*obstacles);
  if (reference_speed_m_s) optimizer_.setReferenceSpeed(*reference_speed_m_s);
  reference_.reset();  // rebuilt at the next step from the drone's position
}

}  // namespace mppi
