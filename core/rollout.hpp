#pragma once
// One MPPI rollout (Alg. 2 lines 6-11): perturb the nominal sequence, clamp, simulate through the
// rotor limits and RK4, and sum every cost term. The CPU backend calls it per rollout on its
// threads, the CUDA backend per GPU thread; both read the same RolloutProblem.
#include <cstdint>

#include "core/dynamics.hpp"
#include "core/input_cost.hpp"
#include "core/noise.hpp"
#include "core/obstacle_cost.hpp"
#include "core/start_state_cost.hpp"
#include "core/tracking_cost.hpp"
#include "core/waypoint_cost.hpp"

namespace mppi::core {

struct CostWeights {
  InputCostWeights input;
  /// The reference term's weights (Eq. 4.4): c^ref along the linear reference; the optimizer
  /// puts the c^pi weights here while the reference is a motion primitive.
  TrackingWeights tracking;
  /// c^pi: tracking a motion primitive and its start state (Eq. 4.9). Not Table 5.2's (800, 5, 5,
  /// 5): with them our flights were slower (1.49x the time-optimal lap on the evaluation tracks,
  /// 12 runs) than with c^ref's values here (1.40x), the velocity term holding the drone to each
  /// primitive's own speed profile (docs/primitive-reference.md, tuning sweep). The lag shares
  /// let the rollouts keep to a primitive's path ahead of or behind its clock
  /// (core/tracking_cost.hpp).
  TrackingWeights primitive{100.0f, 0.01f, 2.0f, 0.01f, 0.35f, 0.1f};
  WaypointReward waypoint;
  ObstacleCostParams obstacle;
};

/// Everything one iteration's rollouts read. Pointers are host or device memory depending on
/// the backend; the problem itself is plain data.
struct RolloutProblem {
  DroneModel model;
  CostWeights weights;
  State initial_state;               ///< x-hat
  Control previous_control;          ///< last command sent, for the first input-change term
  const Control* nominal = nullptr;  ///< u_nom, horizon entries
  const State* reference = nullptr;  ///< x_ref at t + (j+1) dt, horizon entries
  StartStateTarget start_target;     ///< Eq. 4.9, weighted by weights.primitive
  const Vec3* waypoints = nullptr;   ///< remaining waypoints in order, next first
  int waypoint_count = 0;
  const Obstacle* obstacles = nullptr;
  int obstacle_count = 0;
  int horizon_steps = 0;        ///< N
  float dt = 0.01f;             ///< Delta t
  int rollouts = 0;             ///< K (rollout 0 is the noise-free nominal)
  float lambda = 1.0f;          ///< temperature of the weights (Eq. 2.7)
  Control noise_std;            ///< sqrt(diag Sigma)
  std::uint64_t noise_key = 0;  ///< noiseKey(seed, iteration)
};

/// At most this many upcoming waypoints can earn the Eq. 4.8 reward within one rollout.
constexpr int kRewardedWaypoints = 2;

/// The input rollout k applies at step j: the nominal plus its noise (none for k = 0), clamped.
/// The update of Eq. 2.9 averages exactly these, so backends that regenerate the noise instead
/// of storing it call this twice with the same result.
MPPI_HD Control perturbedControl(const RolloutProblem& p, std::uint32_t k, int j) {
  Control u = p.nominal[j];
  if (k != 0) u = u + sampleControlNoise(p.noise_key, k, static_cast<std::uint32_t>(j), p.noise_std);
  return clampToLimits(p.model, u);
}

namespace detail {

/// The cost S_k of one rollout (Eq. 4.2-4.9, 5.1, c_p^w), fed the rollout's states one step at a
/// time, for one combination of the optional terms, chosen once per rollout: a test inside the
/// step loop cost an H100 4.5 us of a 32 us iteration at K=512 N=20 even when the terms were off
/// (docs/gpu.md, "Stored inputs"), the branches splitting the loop body. Obstacles are one of
/// them: without any, the loop holds no collision test at all. It is its own type so that a GPU
/// kernel can sum the costs on one warp while another integrates, with the very same terms in the
/// very same order as the one-thread rollout below (docs/gpu.md, "Split rollouts": the kernel
/// that runs small batches).
template <bool kStartTarget, bool kApproach, bool kObstacles>
struct RolloutCost {
  float cost = 0.0f;
  Control u_prev;
  int target = 0;             // next waypoint this rollout has not reached yet
  const int rewarded;         // waypoints that can earn the Eq. 4.8 reward
  NearestStartState nearest;  // Eq. 4.9 over j = 0..N, the measured state included
  float closest_sq = 0.0f;    // c_p^w over j = 0..N

  /// Starts at the measured state x-hat (x_0).
  MPPI_HD explicit RolloutCost(const RolloutProblem& p)
      : u_prev(p.previous_control),
        rewarded(p.waypoint_count < kRewardedWaypoints ? p.waypoint_count : kRewardedWaypoints) {
    if constexpr (kApproach) closest_sq = squaredNorm(p.initial_state.position - p.waypoints[0]);
    if constexpr (kStartTarget) nearest.visit(p.weights.primitive, p.initial_state, p.start_target.state);
  }
  /// Step j: input u applied, state x reached at t + (j+1) dt.
  MPPI_HD void add(const RolloutProblem& p, int j, const Control& u, const State& x) {
    cost += inputCost(p.weights.input, u, u_prev, p.model.hover_thrust);  // Eq. 4.2
    u_prev = u;
    cost += trackingCost(p.weights.tracking, x, p.reference[j]);  // Eq. 4.3-4.4
    if constexpr (kObstacles)
      cost += obstacleCost(p.weights.obstacle, p.obstacles, p.obstacle_count, x.position);  // Eq. 5.1
    if (target < rewarded && inWaypointNeighbourhood(p.weights.waypoint, x.position, p.waypoints[target])) {
      cost -= p.weights.waypoint.reward;  // Eq. 4.8, once per waypoint, in order
      ++target;
    }
    if constexpr (kStartTarget) nearest.visit(p.weights.primitive, x, p.start_target.state);
    if constexpr (kApproach) closest_sq = fminf(closest_sq, squaredNorm(x.position - p.waypoints[0]));
  }
  MPPI_HD float total(const RolloutProblem& p) const {
    float out = cost;
    if constexpr (kApproach) out += p.weights.waypoint.distance_weight * sqrtf(closest_sq);  // c_p^w (thesis 5.3)
    return out + nearest.term;  // Eq. 4.9 (0 without a target)
  }
};

template <bool kStartTarget, bool kApproach, bool kObstacles>
MPPI_HD float rolloutWith(const RolloutProblem& p, std::uint32_t k, Control* controls) {
  State x = p.initial_state;
  RolloutCost<kStartTarget, kApproach, kObstacles> cost(p);
  // The input is drawn in the step that applies it; drawing step j + 1's during step j was
  // slower (docs/gpu.md, "Input order"): the compiler already overlaps the two.
  for (int j = 0; j < p.horizon_steps; ++j) {
    const Control u = perturbedControl(p, k, j);
    if (controls != nullptr) controls[j] = u;
    x = step(p.model, x, u, p.dt);
    cost.add(p, j, u, x);
  }
  return cost.total(p);
}

struct OneThreadRollout {
  const RolloutProblem& p;
  std::uint32_t k;
  Control* controls;
  template <bool kStartTarget, bool kApproach, bool kObstacles>
  MPPI_HD float run() const {
    return rolloutWith<kStartTarget, kApproach, kObstacles>(p, k, controls);
  }
};

}  // namespace detail

/// Calls `f.template run<kStartTarget, kApproach, kObstacles>()` for the problem's combination
/// of optional terms, so a caller instantiates its loop once per combination.
template <class F>
MPPI_HD auto withCostTerms(const RolloutProblem& p, const F& f) {
  const bool approach = p.weights.waypoint.distance_weight > 0.0f && p.waypoint_count > 0;
  const bool obstacles = p.obstacle_count > 0;
  if (p.start_target.active) {
    if (approach) return obstacles ? f.template run<true, true, true>() : f.template run<true, true, false>();
    return obstacles ? f.template run<true, false, true>() : f.template run<true, false, false>();
  }
  if (approach) return obstacles ? f.template run<false, true, true>() : f.template run<false, true, false>();
  return obstacles ? f.template run<false, false, true>() : f.template run<false, false, false>();
}

/// Simulates rollout k (k = 0 is the noise-free nominal, so the update never loses the current
/// plan) and returns its cost S_k. When `controls` is not null it receives the clamped inputs
/// actually applied, whose offsets from the nominal are the disturbances of Eq. 2.9.
MPPI_HD float rollout(const RolloutProblem& p, std::uint32_t k, Control* controls) {
  return withCostTerms(p, detail::OneThreadRollout{p, k, controls});
}

}  // namespace mppi::core
