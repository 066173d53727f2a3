#pragma once
// Split rollouts: in a small batch a block of kThreads (64 or 128) holds 32 rollouts and spreads
// their work over its warps, so that the dynamics' chain no longer waits for the noise or the
// costs (at K = 512 the kernel has one warp per scheduler, and a rollout's time is the length of
// its own instruction stream): docs/gpu.md, "Split rollouts". The functions are core's - the
// inputs core::perturbedControl, the states core::step, the costs core::detail::RolloutCost, the
// terms of the one-thread rollout in the same order - so the results are the same bits, given
// that nvcc contracts nothing into FMAs (server/mppi/CMakeLists.txt).

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/rollout.hpp"

namespace mppi::cuda {

/// Rollouts a split block holds: one warp's.
constexpr int kSplitRollouts = 32;

/// The states as 3 float4 planes (12 floats) and one float plane (the 13th), each laid out step by
/// step with the 32 lanes consecutive, so that the two warps' accesses have no bank conflicts.
struct SplitStates {
  float4* planes;  ///< plane c, step j, lane: planes[(c * n + j) * 32 + lane]
  float* rate_z;   ///< body_rate.z at [j * 32 + lane], after the planes
  int n;
  MPPI_HD SplitStates(unsigned char* at, int steps)
      : planes(reinterpret_cast<float4*>(at)), rate_z(reinterpret_cast<float*>(planes + 3 * 32 * steps)), n(steps) {}
  __device__ void put(int j, int lane, const core::State& x) const {
    planes[(0 * n + j) * 32 + lane] = make_float4(x.position.x, x.position.y, x.position.z, x.orientation.w);
    planes[(1 * n + j) * 32 + lane] = make_float4(x.orientation.x, x.orientation.y, x.orientation.z, x.velocity.x);
    planes[(2 * n + j) * 32 + lane] = make_float4(x.velocity.y, x.velocity.z, x.body_rate.x, x.body_rate.y);
    rate_z[j * 32 + lane] = x.body_rate.z;
  }
  MPPI_HD core::State get(int j, int lane) const {  // host-callable only so withCostTerms can take it
    const float4 a = planes[(0 * n + j) * 32 + lane], b = planes[(1 * n + j) * 32 + lane];
    const float4 c = planes[(2 * n + j) * 32 + lane];
    core::State x;
    x.position = {a.x, a.y, a.z};
    x.orientation = {a.w, b.x, b.y, b.z};
    x.velocity = {b.w, c.x, c.y};
    x.body_rate = {c.z, c.w, rate_z[j * 32 + lane]};
    return x;
  }
};

/// One step's handover between the integrating warp and the costing warp: named barrier 1 over
/// their 64 threads, once per step on each side. It replaced a progress flag (release by lane 0
/// after __syncwarp, acquire by a spin loop), whose build gave other bits now and then on an
/// H100; FMA contraction turned out to do that too, and the two causes were not separated
/// (docs/gpu.md, 2026-12-21). A barrier is the simpler contract: it orders every lane's stores,
/// and racecheck can follow it. The integrating warp still runs one step ahead while the costing
/// warp sums the step before.
MPPI_HD void handOverStep() {
#ifdef __CUDA_ARCH__
  asm volatile("bar.sync 1, 64;" ::: "memory");
#endif
}

/// Shared bytes of a split block's states for N steps.
constexpr size_t splitStateBytes(int n) { return (sizeof(float4) * 3 + sizeof(float)) * 32 * static_cast<size_t>(n); }

/// The costing warp's loop for one combination of the optional terms: waits at each step's
/// handover for the state the integrating warp has just written.
struct SplitCosts {
  const core::RolloutProblem& p;
  const SplitStates& states;
  const core::Control* row;  ///< this lane's stored inputs
  int lane;
  template <bool kStartTarget, bool kApproach, bool kObstacles>
  MPPI_HD float run() const {
    core::detail::RolloutCost<kStartTarget, kApproach, kObstacles> cost(p);
    for (int j = 0; j < p.horizon_steps; ++j) {
      handOverStep();  // state j is in shared memory
      cost.add(p, j, row[j], states.get(j, lane));
    }
    return cost.total(p);
  }
};

/// Phase 2 of a split block: inputs by every warp, states by warp 0, costs by warp 1. Returns
/// the cost of this thread's rollout (threads 0..31; +inf for the rest, which hold none).
template <int kThreads>
__device__ float splitRollouts(const core::RolloutProblem& p, core::Control* stored, int stored_row,
                               unsigned char* states_at) {
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  const int n = p.horizon_steps;
  const int first = static_cast<int>(blockIdx.x) * kSplitRollouts;
  for (int i = threadIdx.x; i < kSplitRollouts * n; i += kThreads) {
    const int t = i / n, j = i - t * n;
    stored[t * stored_row + j] = core::perturbedControl(p, static_cast<std::uint32_t>(first + t), j);
  }
  const SplitStates states(states_at, n);
  float* costs = reinterpret_cast<float*>(states_at + splitStateBytes(n));  // after the states
  __syncthreads();
  const core::Control* row = stored + lane * stored_row;
  if (warp == 0) {
    core::State x = p.initial_state;
    for (int j = 0; j < n; ++j) {
      x = core::step(p.model, x, row[j], p.dt);
      states.put(j, lane, x);
      handOverStep();
    }
  } else if (warp == 1) {
    costs[lane] = core::withCostTerms(p, SplitCosts{p, states, row, lane});
  }
  __syncthreads();
  return threadIdx.x < kSplitRollouts ? costs[threadIdx.x] : INFINITY;
}

}  // namespace mppi::cuda
