#include "server/mppi/mppi_optimizer.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {

MppiOptimizer::MppiOptimizer(const core::DroneModel& model, const core::MppiSettings& settings, RolloutBackend& backend)
    : model_(model),
      settings_(settings),
      backend_(backend),
      smoother_(settings.input_smoothing_half_width, settings.step_s, settings.control_period_s) {
  const core::Control& v = settings.noise_variance;
  noise_std_ = {std::sqrt(v.thrust), {std::sqrt(v.body_rate.x), std::sqrt(v.body_rate.y), std::sqrt(v.body_rate.z)}};
  // Alg. 2 lines 1-2: start from hover (zero rates, thrust m g).
  nominal_.assign(static_cast<size_t>(settings.horizon_steps), core::hoverControl(model));
  previous_ = core::hoverControl(model);
}

MppiOptimizer::Output MppiOptimizer::iterate(const core::State& measured, const core::State* reference,
                                             const std::vector<core::Vec3>& waypoints, int first_waypoint,
                                             const std::vector<core::Obstacle>& obstacles) {
  return iterate(measured, reference, settings_.costs.tracking, core::StartStateTarget{}, waypoints, first_waypoint,
                 obstacles);
}

MppiOptimizer::Output MppiOptimizer::iterate(const core::State& measured, const core::State* reference,
                                             const core::TrackingWeights& reference_weights,
                                             const core::StartStateTarget& start_target,
                                             const std::vector<core::Vec3>& waypoints, int first_waypoint,
                                             const std::vector<core::Obstacle>& obstacles) {
  core::RolloutProblem p;
  p.model = model_;
  p.weights = settings_.costs;
  p.weights.tracking = reference_weights;
  // The rollouts are rewarded where the controller counts a pass (core/waypoint_cost.hpp).
  p.weights.waypoint.radius_m = core::controllerPassRadius(settings_.costs.waypoint.radius_m);
  p.start_target = start_target;
  p.initial_state = measured;
  p.previous_control = previous_;
  p.nominal = nominal_.data();
  p.reference = reference;
  const int remaining = static_cast<int>(waypoints.size()) - first_waypoint;
  p.waypoints = remaining > 0 ? waypoints.data() + first_waypoint : nullptr;
  p.waypoint_count = remaining > 0 ? remaining : 0;
  p.obstacles = obstacles.empty() ? nullptr : obstacles.data();
  p.obstacle_count = static_cast<int>(obstacles.size());
  p.horizon_steps = settings_.horizon_steps;
  p.dt = settings_.step_s;
  p.noise_std = noise_std_;
  p.noise_key = core::noiseKey(settings_.seed, iteration_);
  p.rollouts = settings_.rollouts;
  p.lambda = settings_.lambda;

  Output out;
  out.stats = backend_.improve(p, nominal_.data());
  if (!finitePlan()) {
    // The last line of defence (inputs are bounded at the service, so this should not happen):
    // a non-finite plan is never flown. Start again from hover; if that fails too, give up.
    ++recoveries_;
    nominal_.assign(nominal_.size(), core::hoverControl(model_));
    out.stats = backend_.improve(p, nominal_.data());
    if (!finitePlan()) throw NonFinitePlan("MPPI produced a non-finite plan, also from hover");
  }
  if (smoother_.smooth(nominal_))
    for (core::Control& u : nominal_) u = core::clampToLimits(model_, u);  // the smoothing may overshoot a limit
  out.command = nominal_.front();
  smoother_.applied(out.command);
  previous_ = out.command;
  ++iteration_;
  shiftNominal(settings_.control_period_s / settings_.step_s);
  return out;
}

bool MppiOptimizer::finitePlan() const {
  for (const core::Control& u : nominal_)
    if (!std::isfinite(u.thrust) || !std::isfinite(u.body_rate.x) || !std::isfinite(u.body_rate.y) ||
        !std::isfinite(u.body_rate.z))
      return false;
  return true;
}

void MppiOptimizer::shiftNominal(float steps) {
  // Alg. 2 lines 15-17 for a shift of one step; fractional shifts interpolate linearly between
  // neighbouring controls (thesis 5.3). The tail repeats the last control.
  const int n = static_cast<int>(nominal_.size());
  repeated_tail_ = std::min(n, static_cast<int>(std::ceil(steps)));
  if (steps == 1.0f) {
    for (int j = 0; j + 1 < n; ++j) nominal_[j] = nominal_[j + 1];
    return;
  }
  shifted_.resize(nominal_.size());
  for (int j = 0; j < n; ++j) {
    const float src = static_cast<float>(j) + steps;
    const int i = static_cast<int>(src);
    if (i >= n - 1) {
      shifted_[j] = nominal_[n - 1];
      continue;
    }
    const float f = src - static_cast<float>(i);
    shifted_[j] = (1.0f - f) * nominal_[i] + f * nominal_[i + 1];
  }
  nominal_.swap(shifted_);
}

}  // namespace mppi
