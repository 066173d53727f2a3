#pragma once
// One drone's controller: MPPI plus the task it flies (waypoints, obstacles), the reference it
// tracks and the waypoint progress. The service holds one per control session.
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "core/waypoint_progress.hpp"
#include "server/mppi/delay_compensator.hpp"
#include "server/mppi/mppi_optimizer.hpp"
#include "server/mppi/primitive_source.hpp"
#include "server/mppi/problem_layout.hpp"
#include "server/mppi/reference_trajectory.hpp"

namespace mppi {

struct ControlTask {
  std::vector<core::Vec3> waypoints;
  std::vector<core::Obstacle> obstacles;
};

/// What a session of these settings and this task needs room for (device memory).
SessionShape sessionShape(const core::MppiSettings& settings, const ControlTask& task);

/// Makes the reference a controller tracks, at the first measured state (the path's start).
/// The seam where the linear reference (thesis 5.3) and the primitive reference (4.2-4.3) plug in.
using ReferenceFactory = std::function<std::unique_ptr<ReferenceTrajectory>(
    const core::State& start, const ControlTask& task, const core::MppiSettings& settings)>;

/// The linear waypoint reference (linear_waypoint_reference.hpp).
ReferenceFactory linearReference();
/// The same, reported as the fallback of a primitive reference that has no primitives at all.
ReferenceFactory linearFallbackReference();
/// Motion primitives of drone model `model` from `source` (primitive_waypoint_reference.hpp);
/// `source` must outlive every controller made with it.
ReferenceFactory primitiveReference(const PrimitiveSource& source, std::string model);

struct ControlStep {
  core::Control command;
  ReferenceStatus reference;      ///< what the step tracked
  core::Vec3 reference_position;  ///< the reference at the state's time
  bool track_complete = false;
  int next_waypoint = 0;  ///< index into the task's waypoints
  int waypoints_passed = 0;
  IterationStats stats;
};

class WaypointController {
 public:
  WaypointController(const core::DroneModel& model, const core::MppiSettings& settings, ControlTask task,
                     std::unique_ptr<RolloutBackend> backend, ReferenceFactory make_reference = linearReference());

  /// One control step for a measured state taken at `stamp_s` (seconds on any clock; a
  /// non-increasing or missing stamp advances the reference by one prediction step).
  /// `command_latency_s`: the client's report for its last command (DroneState.command_latency_s).
  ControlStep update(const core::State& measured, double stamp_s, std::optional<double> command_latency_s = {});
  /// A mission planner's change between two steps (SessionUpdate): `remaining` replaces the
  /// waypoints not yet passed (the passed keep their count), `obstacles` every obstacle, the
  /// linear reference's pace. The nominal plan stays; the reference is rebuilt at the next step
  /// from where the drone is, through the waypoints still to fly.
  void changeTask(std::optional<std::vector<core::Vec3>> remaining,
                  std::optional<std::vector<core::Obstacle>> obstacles, std::optional<float> reference_speed_m_s);
  const ControlTask& task() const { return task_; }
  int waypointsPassed() const { return progress_.passed(); }

  /// The server's own time for the last step, for the delay compensation without reports.
  void reportSolveTime(double solve_s) { delay_.reportSolveTime(solve_s); }
  const DelayCompensator& delayCompensator() const { return delay_; }

  const MppiOptimizer& optimizer() const { return optimizer_; }
  const RolloutBackend& backend() const { return *backend_; }
  const std::vector<core::State>& reference() const { return reference_samples_; }

 private:
  ControlTask task_;
  std::unique_ptr<RolloutBackend> backend_;
  MppiOptimizer optimizer_;
  core::WaypointProgress progress_;
  ReferenceFactory make_reference_;
  std::unique_ptr<ReferenceTrajectory> reference_;  ///< made at the first state (path start)
  int reference_first_ = 0;                         ///< the task's waypoint the reference's own list starts with
  std::vector<core::State> reference_samples_;
  double last_stamp_s_ = 0.0;
  DelayCompensator delay_;
};

}  // namespace mppi
