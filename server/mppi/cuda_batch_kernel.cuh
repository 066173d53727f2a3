#pragma once
// The one kernel of a GPU batch: every drone's rollouts, their costs and the whole weighting
// (Eq. 2.7-2.9) in a single launch, so that an iteration costs one launch and one host wait.
//
// Grid (blocks per drone, drones). Each block
//   1. copies its drone's region (task, nominal, reference, rewarded waypoints, obstacles) into
//      shared memory: from the kernel's parameters when the batch is small enough to travel
//      inside the launch, else with asynchronous 16-byte copies from device memory (or mapped
//      host memory), all in flight at once;
//   2. runs one rollout per thread with core::rollout, the function the CPU backend runs, each
//      keeping the inputs it applied in a shared-memory row when the batch's rows fit; or, in
//      a small batch, splits 32 rollouts over its warps (splitRollouts: the same functions);
//   3. reduces each group of 32 rollouts (one warp's) to a partial log-sum-exp: its minimum
//      cost rho_g, eta_g = sum exp(-(S_k - rho_g) / lambda), the sum of squares and
//      sum_k w_k u_kj for every step j over the rollouts whose weight is not zero, their inputs
//      read back from the rows (or, where the rows do not fit, regenerated from their noise
//      counters: cheap with the thesis's lambda, where almost every weight underflows to zero,
//      but with lambda 10 almost none does, and regenerating 32 rollouts' noise per lane cost
//      10 us of a 37 us iteration on an H100: docs/gpu.md, "Stored inputs");
//   4. the last block of a drone to finish (an atomic counter) combines the group partials,
//      rescaling each by exp(-(rho_g - rho) / lambda), and writes the new nominal and the
//      statistics straight into mapped host memory;
//   5. every block, also one a drone with a smaller K does not need, counts itself done; the
//      last one writes the batch's device time and the sequence number the host waits for. So
//      the host sees the number only once no block of the launch reads its inputs any more, and
//      may overwrite them for the next batch.
// Nothing depends on the order in which blocks run, on the other drones of the batch or on
// whether its blocks were split (groups of 32 either way, combined alike at one block size), so a
// drone gets bit-identical results alone and in any batch of its runner. That holds for the
// arithmetic too: the input path is a flag, not a template parameter, and nothing is contracted
// into FMAs (server/mppi/CMakeLists.txt), so every kernel rounds a rollout alike.
#include <cuda_pipeline_primitives.h>

#include <climits>
#include <cstdint>

#include "core/rollout.hpp"
#include "core/weights.hpp"
#include "server/mppi/cuda_split_rollouts.cuh"
#include "server/mppi/problem_layout.hpp"

namespace mppi::cuda {

/// One drone's work, the header of its region (problem_layout.hpp); the problem's array
/// pointers are bound in shared memory from `layout`.
struct DroneTask {
  core::RolloutProblem problem;  ///< K and lambda included
  RegionLayout layout;
  int blocks;            ///< ceil(K / rollouts a block)
  int groups;            ///< ceil(K / 32): the partials to combine
  int first_group;       ///< this drone's first entry in the group partials
  int partial_controls;  ///< offset of its first group's partial sums (groups x horizon)
  int output_controls;   ///< offset of its new nominal in the output controls
  int stats_index;
  int cost_offset;  ///< into the optional cost copy
};

/// One group's share of the weighting (32 rollouts), relative to its own minimum cost.
struct BlockPartial {
  float min_cost;    ///< rho_g; +inf when no rollout of the group has a finite cost
  float eta;         ///< sum of exp(-(S_k - rho_g) / lambda)
  float eta_sq;      ///< sum of their squares
  float first_cost;  ///< the cost of the group's first rollout (S_0 for group 0)
  int best_rollout;
  int pad[3];
};

struct DroneStats {
  float min_cost;
  float normalizer;
  float effective_samples;
  float nominal_cost;
  int best_rollout;
  int pad[3];
};

/// The start of the mapped output: the host waits for `sequence` to reach its launch's number.
struct OutputHeader {
  unsigned sequence;
  unsigned pad;
  unsigned long long device_ns;  ///< first block start to last block end (%globaltimer)
  /// From the first block start to the last block that finished: staging its region, its
  /// rollouts and partial sums, its drone's combination (the profile of docs/gpu.md).
  unsigned long long phase_ns[3];
};

enum Phase { kStaged = 0, kRolledOut = 1, kCombined = 2 };

struct BatchArgs {
  const unsigned char* regions;  ///< drone d's region at d * region_stride (device or mapped)
  int region_stride;             ///< bytes, a multiple of 16
  int drones;
  BlockPartial* partials;
  core::Control* partial_controls;
  unsigned* drone_counters;       ///< blocks finished per drone; reset by the drone's last block
  unsigned* finished_blocks;      ///< blocks of the grid done; reset by the last one
  unsigned long long* start_ns;   ///< earliest block start; reset to ULLONG_MAX by the last block
  unsigned long long* phase_end;  ///< latest end of each Phase; reset to 0 by the last block
  OutputHeader* header;           ///< mapped host memory
  DroneStats* stats;              ///< mapped host memory, one per drone
  core::Control* controls;        ///< mapped host memory, the new nominals
  float* costs;                   ///< mapped host memory or null: every rollout's cost
  unsigned sequence;
  /// Stored inputs (kernels with kStoredInputs): thread t's applied inputs at shared byte
  /// `stored_inputs_at` + 16 * t * `stored_row`. The row is odd in controls, so a warp's 16-byte
  /// accesses fall in distinct banks.
  int stored_inputs_at;
  int stored_row;
  /// Split rollouts (kernels with kSplit): the states the integrating warp hands to the costing
  /// warp (SplitStates) at this shared byte offset, then the 32 costs.
  int split_states_at;
  /// The regions come in the launch's `inline_regions` (a.regions unused). A flag, not a template
  /// parameter: a drone alone travels inline and in a batch it may be copied, and two
  /// instantiations of the rollout code may round differently (nvcc contracted the split
  /// kernel's multiplies and adds into FMAs in other places in the two: docs/gpu.md,
  /// 2026-12-21), so one rollout code per block shape keeps a drone's bits the same in any batch.
  int inline_input;
};

__device__ __forceinline__ unsigned long long globalTimer() {
  unsigned long long t;
  asm volatile("mov.u64 %0, %%globaltimer;" : "=l"(t));
  return t;
}

/// (value, index) of the smaller value, ties to the lower index: the CPU's first minimum.
__device__ __forceinline__ void keepSmaller(float& value, int& index, float other_value, int other_index) {
  if (other_value < value || (other_value == value && other_index < index)) {
    value = other_value;
    index = other_index;
  }
}

/// Block-wide minimum with its index; every thread gets the result. `scratch` holds 2 x warps.
template <int kThreads>
__device__ void blockArgMin(float& value, int& index, float* scratch_value, int* scratch_index) {
  constexpr int kWarps = kThreads / 32;
  for (int o = 16; o > 0; o >>= 1)
    keepSmaller(value, index, __shfl_xor_sync(0xffffffffu, value, o), __shfl_xor_sync(0xffffffffu, index, o));
  if (kWarps == 1) return;
  if ((threadIdx.x & 31) == 0) {
    scratch_value[threadIdx.x >> 5] = value;
    scratch_index[threadIdx.x >> 5] = index;
  }
  __syncthreads();
  value = scratch_value[0];
  index = scratch_index[0];
  for (int i = 1; i < kWarps; ++i) keepSmaller(value, index, scratch_value[i], scratch_index[i]);
  __syncthreads();
}

/// Block-wide sum in a fixed order (warps in order), so results are reproducible bit for bit.
template <int kThreads>
__device__ float blockSum(float v, float* scratch) {
  constexpr int kWarps = kThreads / 32;
  for (int o = 16; o > 0; o >>= 1) v += __shfl_xor_sync(0xffffffffu, v, o);
  if (kWarps == 1) return v;
  if ((threadIdx.x & 31) == 0) scratch[threadIdx.x >> 5] = v;
  __syncthreads();
  v = 0.0f;
  for (int i = 0; i < kWarps; ++i) v += scratch[i];
  __syncthreads();
  return v;
}

/// exp(-(rho_b - rho) / lambda): the factor that moves a block's sums from its own minimum to
/// the drone's; zero for a block without a finite cost.
__device__ __forceinline__ float blockScale(float block_min, float min_cost, float lambda) {
  return isfinite(block_min) ? core::unnormalizedWeight(block_min, min_cost, lambda) : 0.0f;
}

/// Step j of the per-warp sums (kWarps rows of n controls), added over the warps in order.
template <int kWarps>
__device__ core::Control sumOverWarps(const core::Control* warp_controls, int n, int j) {
  core::Control sum = warp_controls[j];
  for (int i = 1; i < kWarps; ++i) sum = sum + warp_controls[i * n + j];
  return sum;
}

/// Phase 5 (publish), by thread 0 of every block once the block's writes are fenced: the last
/// block of the grid publishes the batch.
__device__ void publishWhenLast(const BatchArgs& a) {
  if (atomicAdd(a.finished_blocks, 1u) != gridDim.x * gridDim.y - 1) return;
  const unsigned long long start = atomicExch(a.start_ns, ULLONG_MAX);
  a.header->device_ns = globalTimer() - start;
  for (int i = 0; i < 3; ++i) a.header->phase_ns[i] = atomicExch(&a.phase_end[i], 0ull) - start;
  atomicExch(a.finished_blocks, 0u);
  __threadfence_system();
  *reinterpret_cast<volatile unsigned*>(&a.header->sequence) = a.sequence;
}

/// Small batches travel inside the launch itself: the regions as a kernel parameter, which the
/// device has on chip when the kernel starts (cheaper than blocks pulling them from mapped host
/// memory: docs/gpu.md, "Inputs"); the whole parameter block stays under the classic 4 KB limit.
constexpr int kInlineBytes = 3840;
struct InlineRegions {
  alignas(16) unsigned char bytes[kInlineBytes];
};

/// Phase 1 (stage): the drone's region into shared memory, every 16-byte copy in flight at once.
template <int kThreads>
__device__ void stageRegion(const BatchArgs& a, const InlineRegions& inline_regions, unsigned char* shared) {
  if (a.inline_input) {
    const auto* region = reinterpret_cast<const uint4*>(inline_regions.bytes + blockIdx.y * a.region_stride);
    for (int i = threadIdx.x; i < a.region_stride / 16; i += kThreads) reinterpret_cast<uint4*>(shared)[i] = region[i];
  } else {
    const unsigned char* region = a.regions + static_cast<size_t>(blockIdx.y) * a.region_stride;
    for (int i = threadIdx.x; i < a.region_stride / 16; i += kThreads)
      __pipeline_memcpy_async(shared + 16 * i, region + 16 * i, 16);
    __pipeline_commit();
    __pipeline_wait_prior(0);
  }
  __syncthreads();
}

/// Block-scope scratch of the reductions.
template <int kThreads>
struct BlockScratch {
  float value[kThreads / 32];
  int index[kThreads / 32];
};

/// Phase 3 (reduce), by every warp that holds rollouts: its group of 32 rollouts' partial
/// log-sum-exp (rho_g, eta_g, sum w^2) and the weighted sum of the group's inputs for every step,
/// written to the group's partial slots. Groups of 32 whatever the block's shape, so that split
/// and one-rollout-a-thread blocks of one block size combine the very same partials in the same
/// order and give the same bits (the combine's order depends on the block size).
/// `stored`: the warp's input rows (kStoredInputs), else the inputs are regenerated.
template <bool kStoredInputs>
__device__ void reduceGroup(const BatchArgs& a, const DroneTask& task, const core::RolloutProblem& p, int group, int k,
                            bool active, float cost, const core::Control* stored) {
  const int lane = threadIdx.x & 31;
  const int n = p.horizon_steps;
  const float lambda = p.lambda;
  float group_min = active && isfinite(cost) ? cost : INFINITY;
  int group_best = active ? k : INT_MAX;
  for (int o = 16; o > 0; o >>= 1)
    keepSmaller(group_min, group_best, __shfl_xor_sync(0xffffffffu, group_min, o),
                __shfl_xor_sync(0xffffffffu, group_best, o));
  const float w = active && isfinite(cost) ? core::unnormalizedWeight(cost, group_min, lambda) : 0.0f;
  float eta = w, eta_sq = w * w;
  for (int o = 16; o > 0; o >>= 1) {  // a butterfly: every lane gets the same bits
    eta += __shfl_xor_sync(0xffffffffu, eta, o);
    eta_sq += __shfl_xor_sync(0xffffffffu, eta_sq, o);
  }
  const unsigned nonzero = __ballot_sync(0xffffffffu, w > 0.0f);
  const int group_first = group * 32;
  if (kStoredInputs) __syncwarp();  // a warp reads only its own lanes' rows
  core::Control* group_controls = a.partial_controls + task.partial_controls + static_cast<size_t>(group) * n;
  for (int j0 = 0; j0 < n; j0 += 32) {
    const int j = j0 + lane;
    core::Control acc{0.0f, {}};
    for (unsigned m = nonzero; m != 0; m &= m - 1) {
      const int src = __ffs(m) - 1;
      const float wk = __shfl_sync(0xffffffffu, w, src);
      if (j < n) {
        // The same clamped inputs either way, so both paths give the same bits.
        const core::Control u = kStoredInputs
                                    ? stored[src * a.stored_row + j]
                                    : core::perturbedControl(p, static_cast<std::uint32_t>(group_first + src), j);
        acc = acc + wk * u;
      }
    }
    if (j < n) group_controls[j] = acc;
  }
  if (lane == 0) {
    BlockPartial& out = a.partials[task.first_group + group];
    out.min_cost = group_min;
    out.eta = eta;
    out.eta_sq = eta_sq;
    out.first_cost = cost;
    out.best_rollout = group_best;
  }
}

/// Step j of the weighted sums of warp `warp`'s groups (b = warp, warp + kWarps, ...), added to
/// `acc` in that order whatever kInFlight is (so the bits do not depend on it). kInFlight groups'
/// loads are issued before any is used; groups past the end or without weight load nothing. Each
/// round waits for one trip to L2, and with groups of 32 rollouts a large K has many: 4 loads in
/// flight made the combine take 30 of a 64 us iteration at K = 16384 on an H100, 32 took it to
/// 11 of 45 us (docs/gpu.md, "2026-12-21, third session").
template <int kWarps, int kInFlight>
__device__ void addWeightedSums(core::Control& acc, const core::Control* sums, const float* group_scale, int groups,
                                int n, int j, int warp) {
  for (int b0 = warp; b0 < groups; b0 += kInFlight * kWarps) {
    float4 v[kInFlight];
    float scale[kInFlight];
#pragma unroll
    for (int u = 0; u < kInFlight; ++u) {
      const int b = b0 + u * kWarps;
      scale[u] = b < groups ? group_scale[b] : 0.0f;
      v[u] = scale[u] > 0.0f ? __ldcg(reinterpret_cast<const float4*>(sums + static_cast<size_t>(b) * n + j))
                             : float4{0.0f, 0.0f, 0.0f, 0.0f};
    }
#pragma unroll
    for (int u = 0; u < kInFlight; ++u)
      if (scale[u] > 0.0f) acc = acc + scale[u] * core::Control{v[u].x, {v[u].y, v[u].z, v[u].w}};
  }
}

/// Phase 4 (combine), by the drone's last block: every group's partial rescaled by
/// exp(-(rho_g - rho) / lambda) (Eq. 2.7-2.9 over all K), the new nominal and the statistics
/// written into mapped host memory.
template <int kThreads>
__device__ void combineDrone(const BatchArgs& a, const DroneTask& task, int n, float lambda,
                             core::Control* warp_controls, BlockScratch<kThreads>& scratch) {
  constexpr int kWarps = kThreads / 32;
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  // Every partial is read once and loads are issued before any is used (dependent L2 reads were
  // slow, docs/gpu.md "combine"): first the groups' statistics into shared memory, then the
  // weighted sums, many groups at a time.
  const BlockPartial* parts = a.partials + task.first_group;
  const core::Control* sums = a.partial_controls + task.partial_controls;
  float* block_scale = reinterpret_cast<float*>(warp_controls + kWarps * n);
  int* block_best_rollout = reinterpret_cast<int*>(block_scale + task.groups);
  float* block_eta = reinterpret_cast<float*>(block_best_rollout + task.groups);
  float* block_eta_sq = block_eta + task.groups;
  float min_cost = INFINITY;
  int best_block = INT_MAX;
  for (int b = threadIdx.x; b < task.groups; b += kThreads) {
    const float m = __ldcg(&parts[b].min_cost);
    block_best_rollout[b] = __ldcg(&parts[b].best_rollout);
    block_eta[b] = __ldcg(&parts[b].eta);
    block_eta_sq[b] = __ldcg(&parts[b].eta_sq);
    block_scale[b] = m;
    keepSmaller(min_cost, best_block, m, b);
  }
  const float nominal_cost = __ldcg(&parts[0].first_cost);
  blockArgMin<kThreads>(min_cost, best_block, scratch.value, scratch.index);
  float total = 0.0f, total_sq = 0.0f;
  for (int b = threadIdx.x; b < task.groups; b += kThreads) {
    const float scale = blockScale(block_scale[b], min_cost, lambda);  // block_scale held rho_b
    block_scale[b] = scale;
    total += scale * block_eta[b];
    total_sq += scale * scale * block_eta_sq[b];
  }
  total = blockSum<kThreads>(total, scratch.value);  // its barrier publishes block_scale
  total_sq = blockSum<kThreads>(total_sq, scratch.value);
  if (kWarps == 1) __syncwarp();
  const int groups = task.groups;  // in a register: the task lives in shared memory
  for (int j0 = 0; j0 < n; j0 += 32) {
    const int j = j0 + lane;
    core::Control acc{0.0f, {}};
    if (j < n) {
      // The same order either way: a drone's few groups take one round of 4, many take rounds of 32.
      if (groups <= 4 * kWarps)
        addWeightedSums<kWarps, 4>(acc, sums, block_scale, groups, n, j, warp);
      else
        addWeightedSums<kWarps, 32>(acc, sums, block_scale, groups, n, j, warp);
    }
    if (j < n) warp_controls[warp * n + j] = acc;
  }
  __syncthreads();
  const float inv_total = 1.0f / total;
  for (int j = threadIdx.x; j < n; j += kThreads)
    a.controls[task.output_controls + j] = inv_total * sumOverWarps<kWarps>(warp_controls, n, j);
  if (threadIdx.x == 0) {
    DroneStats s{};
    s.min_cost = min_cost;
    s.normalizer = total;
    s.effective_samples = total * total / total_sq;
    s.nominal_cost = nominal_cost;
    s.best_rollout = best_block < task.groups ? block_best_rollout[best_block] : 0;
    a.stats[task.stats_index] = s;
    atomicExch(&a.drone_counters[blockIdx.y], 0u);  // every block has counted: ready for the next launch
    atomicMax(&a.phase_end[kCombined], globalTimer());
  }
}

/// The batch kernel: stage, roll out, reduce, combine (the drone's last block), publish (the
/// grid's last block). kStoredInputs: the rollouts keep their inputs in shared memory for the reduction. kSplit
/// (with kStoredInputs): 32 rollouts a block, split over its warps (splitRollouts).
template <int kThreads, bool kStoredInputs, bool kSplit = false>
__global__ void __launch_bounds__(kThreads)
    mppiBatchKernel(BatchArgs a, const __grid_constant__ InlineRegions inline_regions) {
  static_assert(!kSplit || (kStoredInputs && kThreads >= 64), "split blocks read stored inputs and need two warps");
  extern __shared__ __align__(16) unsigned char shared[];
  __shared__ BlockScratch<kThreads> scratch;
  __shared__ bool last_block;
  const unsigned long long started = globalTimer();

  stageRegion<kThreads>(a, inline_regions, shared);
  const DroneTask& task = *reinterpret_cast<const DroneTask*>(shared);
  if (static_cast<int>(blockIdx.x) >= task.blocks) {  // this drone needs fewer blocks
    if (threadIdx.x == 0) publishWhenLast(a);
    return;
  }
  if (threadIdx.x == 0) {
    atomicMin(a.start_ns, started);
    atomicMax(&a.phase_end[kStaged], globalTimer());
  }
  core::RolloutProblem p = task.problem;
  bindProblemArrays(p, task.layout.arrays, shared + task.layout.arrays_at);
  // Per-warp sums over the horizon, after the region.
  auto* warp_controls = reinterpret_cast<core::Control*>(shared + a.region_stride);

  // Phase 2 (roll out): one rollout per thread, core::rollout as on the CPU, or split.
  constexpr int kRolloutsPerBlock = kSplit ? kSplitRollouts : kThreads;
  const int k = static_cast<int>(blockIdx.x) * kRolloutsPerBlock + static_cast<int>(threadIdx.x);
  const bool active = static_cast<int>(threadIdx.x) < kRolloutsPerBlock && k < p.rollouts;
  auto* stored = kStoredInputs ? reinterpret_cast<core::Control*>(shared + a.stored_inputs_at) : nullptr;
  float cost;
  if constexpr (kSplit) {
    cost = splitRollouts<kThreads>(p, stored, a.stored_row, shared + a.split_states_at);
    if (!active) cost = INFINITY;
  } else {
    core::Control* own_row = kStoredInputs ? stored + threadIdx.x * a.stored_row : nullptr;
    cost = active ? core::rollout(p, static_cast<std::uint32_t>(k), own_row) : INFINITY;
  }
  if (a.costs != nullptr && active) a.costs[task.cost_offset + k] = cost;

  {
    const int warp = static_cast<int>(threadIdx.x) >> 5;
    const int group = kSplit ? (warp == 0 ? static_cast<int>(blockIdx.x) : -1)
                             : static_cast<int>(blockIdx.x) * (kThreads / 32) + warp;
    if (group >= 0 && group < task.groups)
      reduceGroup<kStoredInputs>(a, task, p, group, k, active, cost,
                                 kStoredInputs ? stored + (kSplit ? 0 : warp * 32) * a.stored_row : nullptr);
  }

  // The drone's last block combines the partials (threadFenceReduction pattern). Costs written
  // to host memory must be visible before the sequence number, hence the system fence. (A device
  // fence here and below, relying on the grid's last block's system fence, was tried with the
  // split kernel and suspected of the bit-for-bit failures of 2026-12-21; the failures were FMA
  // contraction instead, and the system fences stayed: docs/gpu.md.)
  if (threadIdx.x == 0) atomicMax(&a.phase_end[kRolledOut], globalTimer());  // fenced below
  if (a.costs != nullptr)
    __threadfence_system();
  else
    __threadfence();
  __syncthreads();
  if (threadIdx.x == 0) {
    last_block = atomicAdd(&a.drone_counters[blockIdx.y], 1u) == static_cast<unsigned>(task.blocks) - 1;
  }
  __syncthreads();
  if (!last_block) {
    if (threadIdx.x == 0) publishWhenLast(a);
    return;
  }
  __threadfence();
  combineDrone<kThreads>(a, task, p.horizon_steps, p.lambda, warp_controls, scratch);

  // The drone's results reach host memory before the block counts itself done.
  __threadfence_system();
  __syncthreads();
  if (threadIdx.x == 0) publishWhenLast(a);
}

}  // namespace mppi::cuda
