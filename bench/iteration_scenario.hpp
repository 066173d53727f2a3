#pragma once
// The task both iteration benchmarks (CPU and CUDA) time: a drone in flight with waypoints
// ahead (the Eq. 4.8 reward is live) and four obstacles (Eq. 5.1 is evaluated), so every cost
// term is in the numbers. With `primitive_terms` the rollouts also carry the primitive
// reference's terms: the c^pi tracking weights and the Eq. 4.9 start-state search.
#include <vector>

#include "server/mppi/linear_waypoint_reference.hpp"
#include "server/mppi/mppi_optimizer.hpp"

namespace mppi::bench {

struct IterationScenario {
  std::vector<core::Vec3> waypoints{{0.8f, 0.2f, 5.0f}, {3.0f, 2.0f, 6.0f}, {6.0f, 0.0f, 5.0f}};
  std::vector<core::Obstacle> obstacles;
  LinearWaypointReference reference{{0.0f, 0.0f, 5.0f}, waypoints, 6.0f, 1.5f};
  std::vector<core::State> samples;
  core::State state;
  bool primitive_terms = false;

  explicit IterationScenario(int horizon) : samples(static_cast<size_t>(horizon)) {
    for (int i = 0; i < 4; ++i)
      obstacles.push_back(core::Obstacle::cylinder(1.5f * static_cast<float>(i), 3.0f, 0.4f, 0.0f, 10.0f));
    state.position = {0.0f, 0.0f, 5.0f};
    state.velocity = {2.0f, 0.5f, 0.0f};
  }

  /// One control step as the service does it: move the reference, sample it, iterate.
  MppiOptimizer::Output step(MppiOptimizer& optimizer) {
    const core::MppiSettings& s = optimizer.settings();
    reference.advance(state, s.control_period_s);
    reference.sample(s.step_s, s.horizon_steps, samples.data());
    if (!primitive_terms) return optimizer.iterate(state, samples.data(), waypoints, 0, obstacles);
    core::StartStateTarget target;  // the next primitive starts at the second waypoint, at 5 m/s
    target.active = true;
    target.state.position = waypoints[1];
    target.state.velocity = {4.0f, -3.0f, 0.0f};
    return optimizer.iterate(state, samples.data(), s.costs.primitive, target, waypoints, 0, obstacles);
  }
};

}  // namespace mppi::bench
