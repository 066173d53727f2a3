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
//      keeping the inputs it applied in a shared-memory row when the batch's rows fit;
//   3. reduces its own rollouts to a partial log-sum-exp: its minimum cost rho_b, eta_b =
//      sum exp(-(S_k - rho_b) / lambda), the sum of squares and sum_k w_k u_kj for every step j
//      over the rollouts whose weight is not zero, their inputs read back from the rows (or,
//      where the rows do not fit, regenerated from their noise counters: cheap with the
//      thesis's lambda, where almost every weight underflows to zero, but with lambda 10 almost
//      none does, and regenerating 32 rollouts' noise per lane cost 10 us of a 37 us iteration
//      on an H100: docs/gpu.md, "Stored inputs");
//   4. the last block of a drone to finish (an atomic counter) combines the partials,
//      rescaling each by exp(-(rho_b - rho) / lambda), and writes the new nominal and the
//      statistics straight into mapped host memory;
//   5. every block, also one a drone with a smaller K does not need, counts itself done; the
//      last one writes the batch's device time and the sequence number the host waits for. So
//      the host sees the number only once no block of the launch reads its inputs any more, and
//      may overwrite them for the next batch.
// Nothing depends on the order in which blocks run or on the other drones of the batch, so a
// drone gets bit-identical results alone and in any batch.
#include <cuda_pipeline_primitives.h>

#include <climits>
#include <cstdint>

#include "core/rollout.hpp"
#include "core/weights.hpp"
#include "server/mppi/problem_layout.hpp"

namespace mppi::cuda {

/// One drone's work, the header of its region (problem_layout.hpp); the problem's array
/// pointers are bound in shared memory from `layout`.
struct DroneTask {
  core::RolloutProblem problem;  ///< K and lambda included
  RegionLayout layout;
  int blocks;            ///< ceil(K / block threads)
  int first_block;       ///< this drone's first entry in the block partials
  int partial_controls;  ///< offset of its first block's partial sums (blocks x horizon)
  int output_controls;   ///< offset of its new nominal in the output controls
  int stats_index;
  int cost_offset;  ///< into the optional cost copy
};

/// One block's share of the weighting, relative to its own minimum cost.
struct BlockPartial {
  float min_cost;    ///< rho_b; +inf when no rollout of the block has a finite cost
  float eta;         ///< sum of exp(-(S_k - rho_b) / lambda)
  float eta_sq;      ///< sum of their squares
  float first_cost;  ///< the cost of the block's first rollout (S_0 for block 0)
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
template <int kThreads, bool kInline>
__device__ void stageRegion(const BatchArgs& a, const InlineRegions& inline_regions, unsigned char* shared) {
  if (kInline) {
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

/// Phase 3 (reduce): this block's partial log-sum-exp (rho_b, eta_b, sum w^2) and the
/// weighted sum of its rollouts' inputs for every step, written to the block's partial slots.
/// `stored`: the block's input rows (kStoredInputs), else the inputs are regenerated.
template <int kThreads, bool kStoredInputs>
__device__ void reduceBlock(const BatchArgs& a, const DroneTask& task, const core::RolloutProblem& p, int k,
                            bool active, float cost, const core::Control* stored, core::Control* warp_controls,
                            BlockScratch<kThreads>& scratch) {
  constexpr int kWarps = kThreads / 32;
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  const int n = p.horizon_steps;
  const float lambda = p.lambda;
  float block_min = active && isfinite(cost) ? cost : INFINITY;
  int block_best = active ? k : INT_MAX;
  blockArgMin<kThreads>(block_min, block_best, scratch.value, scratch.index);
  const float w = active && isfinite(cost) ? core::unnormalizedWeight(cost, block_min, lambda) : 0.0f;
  const float eta = blockSum<kThreads>(w, scratch.value);
  const float eta_sq = blockSum<kThreads>(w * w, scratch.value);
  const unsigned nonzero = __ballot_sync(0xffffffffu, w > 0.0f);
  const int warp_first = static_cast<int>(blockIdx.x) * kThreads + warp * 32;
  if (kStoredInputs) __syncwarp();  // a warp reads only its own lanes' rows
  for (int j0 = 0; j0 < n; j0 += 32) {
    const int j = j0 + lane;
    core::Control acc{0.0f, {}};
    for (unsigned m = nonzero; m != 0; m &= m - 1) {
      const int src = __ffs(m) - 1;
      const float wk = __shfl_sync(0xffffffffu, w, src);
      if (j < n) {
        // The same clamped inputs either way, so both paths give the same bits.
        const core::Control u = kStoredInputs
                                    ? stored[(warp * 32 + src) * a.stored_row + j]
                                    : core::perturbedControl(p, static_cast<std::uint32_t>(warp_first + src), j);
        acc = acc + wk * u;
      }
    }
    if (j < n) warp_controls[warp * n + j] = acc;
  }
  __syncthreads();
  core::Control* block_controls = a.partial_controls + task.partial_controls + static_cast<size_t>(blockIdx.x) * n;
  for (int j = threadIdx.x; j < n; j += kThreads) block_controls[j] = sumOverWarps<kWarps>(warp_controls, n, j);
  if (threadIdx.x == 0) {
    BlockPartial& out = a.partials[task.first_block + blockIdx.x];
    out.min_cost = block_min;
    out.eta = eta;
    out.eta_sq = eta_sq;
    out.first_cost = cost;
    out.best_rollout = block_best;
  }
}

/// Phase 4 (combine), by the drone's last block: every partial rescaled by
/// exp(-(rho_b - rho) / lambda) (Eq. 2.7-2.9 over all K), the new nominal and the statistics
/// written into mapped host memory.
template <int kThreads>
__device__ void combineDrone(const BatchArgs& a, const DroneTask& task, int n, float lambda,
                             core::Control* warp_controls, BlockScratch<kThreads>& scratch) {
  constexpr int kWarps = kThreads / 32;
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  // Every partial is read once, all loads independent (dependent L2 reads per block were slow,
  // docs/gpu.md "combine"); the scales and best indices wait in shared memory.
  const BlockPartial* parts = a.partials + task.first_block;
  float* block_scale = reinterpret_cast<float*>(warp_controls + kWarps * n);
  int* block_best_rollout = reinterpret_cast<int*>(block_scale + task.blocks);
  float min_cost = INFINITY;
  int best_block = INT_MAX;
  for (int b = threadIdx.x; b < task.blocks; b += kThreads) {
    const float m = __ldcg(&parts[b].min_cost);
    block_scale[b] = m;
    block_best_rollout[b] = __ldcg(&parts[b].best_rollout);
    keepSmaller(min_cost, best_block, m, b);
  }
  const float nominal_cost = __ldcg(&parts[0].first_cost);
  blockArgMin<kThreads>(min_cost, best_block, scratch.value, scratch.index);
  float total = 0.0f, total_sq = 0.0f;
  for (int b = threadIdx.x; b < task.blocks; b += kThreads) {
    const float scale = blockScale(block_scale[b], min_cost, lambda);  // block_scale held rho_b
    block_scale[b] = scale;
    total += scale * __ldcg(&parts[b].eta);
    total_sq += scale * scale * __ldcg(&parts[b].eta_sq);
  }
  total = blockSum<kThreads>(total, scratch.value);  // its barrier publishes block_scale
  total_sq = blockSum<kThreads>(total_sq, scratch.value);
  if (kWarps == 1) __syncwarp();
  const core::Control* sums = a.partial_controls + task.partial_controls;
  for (int j0 = 0; j0 < n; j0 += 32) {
    const int j = j0 + lane;
    core::Control acc{0.0f, {}};
    for (int b = warp; b < task.blocks; b += kWarps) {
      const float scale = block_scale[b];
      if (scale > 0.0f && j < n) {
        const float4 v = __ldcg(reinterpret_cast<const float4*>(sums + static_cast<size_t>(b) * n + j));
        acc = acc + scale * core::Control{v.x, {v.y, v.z, v.w}};
      }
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
    s.best_rollout = best_block < task.blocks ? block_best_rollout[best_block] : 0;
    a.stats[task.stats_index] = s;
    atomicExch(&a.drone_counters[blockIdx.y], 0u);  // every block has counted: ready for the next launch
    atomicMax(&a.phase_end[kCombined], globalTimer());
  }
}

/// The batch kernel: stage, roll out, reduce, combine (the drone's last block), publish (the
/// grid's last block). kInline: the regions come in `inline_regions` (a.regions unused).
/// kStoredInputs: the rollouts keep their inputs in shared memory for the reduction.
template <int kThreads, bool kInline, bool kStoredInputs>
__global__ void __launch_bounds__(kThreads)
    mppiBatchKernel(BatchArgs a, const __grid_constant__ InlineRegions inline_regions) {
  extern __shared__ __align__(16) unsigned char shared[];
  __shared__ BlockScratch<kThreads> scratch;
  __shared__ bool last_block;
  const unsigned long long started = globalTimer();

  stageRegion<kThreads, kInline>(a, inline_regions, shared);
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

  // Phase 2 (roll out): one rollout per thread, core::rollout as on the CPU.
  const int k = static_cast<int>(blockIdx.x) * kThreads + static_cast<int>(threadIdx.x);
  const bool active = k < p.rollouts;
  auto* stored = kStoredInputs ? reinterpret_cast<core::Control*>(shared + a.stored_inputs_at) : nullptr;
  core::Control* own_row = kStoredInputs ? stored + threadIdx.x * a.stored_row : nullptr;
  const float cost = active ? core::rollout(p, static_cast<std::uint32_t>(k), own_row) : INFINITY;
  if (a.costs != nullptr && active) a.costs[task.cost_offset + k] = cost;

  reduceBlock<kThreads, kStoredInputs>(a, task, p, k, active, cost, stored, warp_controls, scratch);

  // The drone's last block combines the partials (threadFenceReduction pattern). Costs written
  // to host memory must be visible before the sequence number, hence the system fence.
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
