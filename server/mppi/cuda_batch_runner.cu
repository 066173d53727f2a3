// CUDA implementation of CudaBatchRunner: the host side of a batch (layout, memory, launch,
// wait). The kernel is in cuda_batch_kernel.cuh; it runs core/rollout.hpp, the functions the CPU
// backend runs, compiled for the device.
#include <cuda_runtime.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "server/mppi/cuda_batch_kernel.cuh"
#include "server/mppi/cuda_batch_runner.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace mppi {
namespace {

using cuda::BatchArgs;
using cuda::BlockPartial;
using cuda::DroneStats;
using cuda::DroneTask;
using cuda::OutputHeader;

void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw std::runtime_error(std::string("CUDA ") + what + ": " + cudaGetErrorString(e));
}

/// The region of one drone: its DroneTask header, then its problem's arrays.
RegionLayout droneRegion(const ProblemDims& d) { return regionLayout(static_cast<int>(sizeof(DroneTask)), d); }

/// A device allocation that only grows.
struct DeviceBuffer {
  void* ptr = nullptr;
  size_t capacity = 0;
  /// Returns true when it was (re)allocated.
  bool ensure(size_t bytes) {
    if (bytes <= capacity) return false;
    bytes = std::max(bytes, capacity * 2);
    if (ptr) check(cudaFree(ptr), "cudaFree");
    ptr = nullptr;
    check(cudaMalloc(&ptr, bytes), "cudaMalloc");
    capacity = bytes;
    return true;
  }
  ~DeviceBuffer() {
    if (ptr) cudaFree(ptr);
  }
};

/// Pinned host memory mapped into the device's address space (the kernel reads or writes it
/// over PCIe). Write-combined for what only the host writes and only the device reads.
struct MappedBuffer {
  void* host = nullptr;
  void* device = nullptr;
  size_t capacity = 0;
  bool write_combined = false;
  void ensure(size_t bytes) {
    if (bytes <= capacity) return;
    bytes = std::max(bytes, capacity * 2);
    if (host) check(cudaFreeHost(host), "cudaFreeHost");
    host = device = nullptr;
    // Portable: pinned for every device's context, as the runners of several GPUs share a process.
    const unsigned flags = cudaHostAllocMapped | cudaHostAllocPortable | (write_combined ? cudaHostAllocWriteCombined : 0u);
    check(cudaHostAlloc(&host, bytes, flags), "cudaHostAlloc");
    std::memset(host, 0, bytes);
    check(cudaHostGetDevicePointer(&device, host, 0), "cudaHostGetDevicePointer");
    capacity = bytes;
  }
  ~MappedBuffer() {
    if (host) cudaFreeHost(host);
  }
};

/// Device-side bookkeeping of the last-block pattern; valid (counters zero, start at
/// ULLONG_MAX) between batches.
struct Bookkeeping {
  unsigned long long start_ns;
  unsigned long long phase_end[3];
  unsigned finished_blocks;
  unsigned pad;
};

constexpr auto kBatchTimeout = std::chrono::seconds(10);

/// The kernels' own static shared memory (at most 48 bytes by ptxas -v), counted against the
/// same per-block limit as the dynamic part.
constexpr size_t kStaticSharedSlack = 64;

/// The dynamic shared memory each kernel may use on the runner's device, raised as launches need
/// it: the limit is an attribute of the function on the current device, so it is tracked per
/// runner (one device each), not per process.
using SharedOptIns = std::unordered_map<const void*, size_t>;

template <int kThreads, bool kStoredInputs, bool kSplit = false>
void launch(const dim3& grid, size_t shared_bytes, cudaStream_t stream, const BatchArgs& args,
            const cuda::InlineRegions& inline_regions, SharedOptIns& opted_in) {
  const auto kernel = cuda::mppiBatchKernel<kThreads, kStoredInputs, kSplit>;
  // Under the default limit (48 KB, the static part included) no opt-in is needed.
  const auto it = opted_in.try_emplace(reinterpret_cast<const void*>(kernel), 48 * 1024 - kStaticSharedSlack).first;
  if (shared_bytes > it->second) {
    check(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(shared_bytes)),
          "shared memory opt-in");
    it->second = shared_bytes;
  }
  kernel<<<grid, kThreads, shared_bytes, stream>>>(args, inline_regions);
}

template <int kThreads>
void launch(bool stored_inputs, bool split, const dim3& grid, size_t shared_bytes, cudaStream_t stream,
            const BatchArgs& args, const cuda::InlineRegions& inline_regions, SharedOptIns& opted_in) {
  if constexpr (kThreads >= 64) {  // split blocks need a warp for the dynamics and one for the costs
    if (split) {                   // planBatch splits only where the inputs are stored
      launch<kThreads, true, true>(grid, shared_bytes, stream, args, inline_regions, opted_in);
      return;
    }
  }
  if (stored_inputs)
    launch<kThreads, true>(grid, shared_bytes, stream, args, inline_regions, opted_in);
  else
    launch<kThreads, false>(grid, shared_bytes, stream, args, inline_regions, opted_in);
}

}  // namespace

int cudaDeviceCount() {
  int count = 0;
  return cudaGetDeviceCount(&count) == cudaSuccess ? count : 0;
}

CudaDeviceInfo probeCudaDevice(int ordinal) {
  CudaDeviceInfo info;
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess || count == 0) {
    const bool no_driver = e == cudaErrorInsufficientDriver || e == cudaErrorNoDevice || count == 0;
    info.description = std::string("no usable CUDA device") + (no_driver ? " (no NVIDIA GPU or driver here)" : "") +
                       ": " + (e != cudaSuccess ? cudaGetErrorString(e) : "none found");
    return info;
  }
  if (ordinal < 0 || ordinal >= count) {
    info.description = "no CUDA device " + std::to_string(ordinal) + " (this process sees " + std::to_string(count) + ")";
    return info;
  }
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, ordinal) != cudaSuccess) {
    info.description = "no usable CUDA device: cannot read device " + std::to_string(ordinal);
    return info;
  }
  info.available = true;
  info.multiprocessors = prop.multiProcessorCount;
  info.description = std::string(prop.name) + " (sm_" + std::to_string(prop.major) + std::to_string(prop.minor) + ", " +
                     std::to_string(prop.multiProcessorCount) + " SMs)";
  return info;
}

struct CudaBatchRunner::Impl {
  CudaDeviceInfo device;
  int ordinal = 0;  ///< set current on every call: any session thread may lead a batch
  cudaStream_t stream = nullptr;
  int block_threads = 128;
  CudaInputPath input_path = CudaInputPath::kAuto;
  bool store_inputs = true;
  bool split_rollouts = true;
  size_t max_shared = 0;
  MappedBuffer input;       ///< the drones' regions, written by the host (write-combined)
  DeviceBuffer input_copy;  ///< the same, copied to the device for large grids
  MappedBuffer output;      ///< header, stats, new nominals
  MappedBuffer cost_copy;   ///< every rollout's cost, when asked for
  DeviceBuffer partials, partial_controls, counters, bookkeeping;
  unsigned sequence = 0;
  bool needs_reset = true;  ///< the bookkeeping must be (re)initialized before the next launch
  bool in_doubt = false;    ///< a batch failed: its kernel may still run, its counters half counted
  /// After a failed batch: wait for the device before any buffer is touched or freed.
  void settle() {
    if (!in_doubt) return;
    check(cudaStreamSynchronize(stream), "after a failed batch");
    in_doubt = false;
    needs_reset = true;
  }
  BatchTiming timing;
  std::vector<DroneTask> tasks;        ///< host copy: the input buffer is write-combined, never read back
  cuda::InlineRegions inline_regions;  ///< the launch's parameter copy of small batches
  SharedOptIns opted_in;               ///< per kernel, on this runner's device
};

CudaBatchRunner::CudaBatchRunner(const CudaTuning& tuning) : impl_(std::make_unique<Impl>()) {
  if (const std::string e = validateCudaTuning(tuning); !e.empty()) throw std::invalid_argument(e);
  impl_->device = probeCudaDevice(tuning.device);
  if (!impl_->device.available) throw std::runtime_error(impl_->device.description);
  impl_->ordinal = tuning.device;
  check(cudaSetDevice(impl_->ordinal), "cudaSetDevice");
  check(cudaStreamCreateWithFlags(&impl_->stream, cudaStreamNonBlocking), "cudaStreamCreate");
  int max_shared = 0;
  check(cudaDeviceGetAttribute(&max_shared, cudaDevAttrMaxSharedMemoryPerBlockOptin, impl_->ordinal),
        "shared memory limit");
  impl_->max_shared = static_cast<size_t>(max_shared);
  impl_->block_threads = tuning.block_threads;
  impl_->input_path = tuning.input_path;
  impl_->store_inputs = tuning.store_inputs;
  impl_->split_rollouts = tuning.split_rollouts;
  impl_->input.write_combined = true;
  reserve({1, 512, {40, core::kRewardedWaypoints, 16}});
}

CudaBatchRunner::~CudaBatchRunner() {
  if (!impl_) return;
  cudaSetDevice(impl_->ordinal);  // the buffers below are freed on their own device
  cudaStreamSynchronize(impl_->stream);
  cudaStreamDestroy(impl_->stream);
}

const CudaDeviceInfo& CudaBatchRunner::device() const { return impl_->device; }
BatchTiming CudaBatchRunner::lastTiming() const { return impl_->timing; }

void CudaBatchRunner::reserve(const BatchCapacity& c) {
  Impl& m = *impl_;
  check(cudaSetDevice(m.ordinal), "cudaSetDevice");
  m.settle();
  const int drones = std::max(c.drones, 1);
  const size_t stride = droneRegion(c.max_dims).bytes;
  const size_t blocks = static_cast<size_t>(c.rollouts) / 32 + drones;  // 32: the smallest block
  const size_t n = static_cast<size_t>(c.max_dims.horizon_steps);
  m.input.ensure(stride * drones);
  m.input_copy.ensure(stride * drones);
  m.output.ensure(sizeof(OutputHeader) + sizeof(DroneStats) * drones + sizeof(core::Control) * drones * n);
  m.partials.ensure(sizeof(BlockPartial) * blocks);
  m.partial_controls.ensure(sizeof(core::Control) * blocks * n);
  if (m.counters.ensure(sizeof(unsigned) * drones)) m.needs_reset = true;
  if (m.bookkeeping.ensure(sizeof(Bookkeeping))) m.needs_reset = true;
}

namespace {

/// A batch once laid out: sizes of everything it touches, decided before anything is written.
struct BatchPlan {
  long total_k = 0, total_blocks = 0;
  int max_blocks = 0, max_groups = 0;
  ProblemDims max_dims;
  size_t stride = 0;            ///< bytes per drone region
  size_t shared_bytes = 0;      ///< dynamic shared memory per block
  size_t stored_inputs_at = 0;  ///< shared byte offset of the stored-input rows
  int stored_row = 0;           ///< controls per row; 0: the rows do not fit, inputs are regenerated
  bool want_costs = false;
  bool split = false;          ///< 32 rollouts a block, split over its warps
  size_t split_states_at = 0;  ///< shared byte offset of the split blocks' states
  int rollouts_per_block = 0;  ///< 32 when split, else the block's threads
  bool inline_input = false;  ///< the regions travel in the launch's parameters
  bool copy_input = false;    ///< the regions are copied to the device before the kernel
};

}  // namespace

/// Phase "layout": every drone's region and block count; throws before anything is written
/// when the batch cannot run.
static BatchPlan planBatch(const BatchItem* items, int count, int threads, CudaInputPath input_path, bool store_inputs,
                           bool split_rollouts, int multiprocessors, size_t max_shared) {
  BatchPlan plan;
  long total_groups = 0;  // of 32 rollouts: the partials, and the blocks when split
  for (int i = 0; i < count; ++i) {
    const core::RolloutProblem& p = *items[i].problem;
    if (p.rollouts < 1 || p.horizon_steps < 1)
      throw std::runtime_error("CUDA batch: a drone with no rollouts or steps");
    const ProblemDims d = problemDims(p);
    const int blocks = (p.rollouts + threads - 1) / threads;
    const int groups = (p.rollouts + cuda::kSplitRollouts - 1) / cuda::kSplitRollouts;
    total_groups += groups;
    plan.max_groups = std::max(plan.max_groups, groups);
    plan.total_k += p.rollouts;
    plan.total_blocks += blocks;
    plan.max_blocks = std::max(plan.max_blocks, blocks);
    plan.max_dims.horizon_steps = std::max(plan.max_dims.horizon_steps, d.horizon_steps);
    plan.max_dims.waypoints = std::max(plan.max_dims.waypoints, d.waypoints);
    plan.max_dims.obstacles = std::max(plan.max_dims.obstacles, d.obstacles);
    plan.stride = std::max<size_t>(plan.stride, droneRegion(d).bytes);
    plan.want_costs = plan.want_costs || items[i].costs != nullptr;
  }
  const int n = plan.max_dims.horizon_steps;
  // The region, then per-warp sums over the horizon, then a scale, a best index and the two
  // eta sums per group of 32 rollouts, then (where they fit) one row of applied inputs per rollout; split
  // blocks then the states handed from warp to warp and the 32 costs.
  const size_t shared_before_rows =
      plan.stride + sizeof(core::Control) * (threads / 32) * n + (3 * sizeof(float) + sizeof(int)) * plan.max_groups;
  const int row = n | 1;  // odd: conflict-free 16-byte accesses across a warp
  if (split_rollouts && store_inputs && threads >= 64 && total_groups <= multiprocessors) {
    const size_t rows_at = (shared_before_rows + 15) / 16 * 16;
    const size_t states_at = rows_at + sizeof(core::Control) * cuda::kSplitRollouts * row;
    const size_t bytes = states_at + cuda::splitStateBytes(n) + sizeof(float) * cuda::kSplitRollouts;
    if (bytes + kStaticSharedSlack <= max_shared) {
      plan.split = true;
      plan.rollouts_per_block = cuda::kSplitRollouts;
      plan.total_blocks = total_groups;
      plan.max_blocks = plan.max_groups;
      plan.stored_inputs_at = rows_at;
      plan.stored_row = row;
      plan.split_states_at = states_at;
      plan.shared_bytes = bytes;
    }
  }
  if (!plan.split) {
    plan.rollouts_per_block = threads;
    plan.shared_bytes = shared_before_rows;
  }
  if (plan.total_k > INT_MAX || total_groups * n > INT_MAX)
    throw std::runtime_error("CUDA batch: more than 2^31 rollouts or partial sums in one batch");
  if (plan.shared_bytes + kStaticSharedSlack > max_shared)
    throw std::runtime_error("CUDA batch: a problem needs " + std::to_string(plan.shared_bytes) +
                             " bytes of shared memory, the device has " + std::to_string(max_shared));
  const size_t rows_at = (plan.shared_bytes + 15) / 16 * 16;
  const size_t with_rows = rows_at + sizeof(core::Control) * static_cast<size_t>(threads) * row;
  if (!plan.split && store_inputs && with_rows + kStaticSharedSlack <= max_shared) {
    plan.stored_inputs_at = rows_at;
    plan.stored_row = row;
    plan.shared_bytes = with_rows;
  }
  plan.inline_input = input_path == CudaInputPath::kAuto && plan.stride * count <= sizeof(cuda::InlineRegions);
  plan.copy_input = input_path == CudaInputPath::kCopy || (input_path == CudaInputPath::kAuto && !plan.inline_input);
  return plan;
}

void CudaBatchRunner::run(BatchItem* items, int count) {
  if (count <= 0) return;
  Impl& m = *impl_;
  check(cudaSetDevice(m.ordinal), "cudaSetDevice");
  m.settle();
  const int threads = m.block_threads;
  const BatchPlan plan = planBatch(items, count, threads, m.input_path, m.store_inputs, m.split_rollouts,
                                   m.device.multiprocessors, m.max_shared);
  // Covers this batch: its stride and block count are within what reserve() sizes for.
  reserve({count, plan.total_k, plan.max_dims});
  if (plan.want_costs) m.cost_copy.ensure(sizeof(float) * plan.total_k);

  if (m.needs_reset) {  // on the batch's own stream, so the kernel is ordered after it
    auto* bk = static_cast<Bookkeeping*>(m.bookkeeping.ptr);
    check(cudaMemsetAsync(m.counters.ptr, 0, m.counters.capacity, m.stream), "reset counters");
    check(cudaMemsetAsync(bk, 0, sizeof(Bookkeeping), m.stream), "reset bookkeeping");
    check(cudaMemsetAsync(&bk->start_ns, 0xff, sizeof bk->start_ns, m.stream), "reset start time");  // ULLONG_MAX
    m.needs_reset = false;
  }

  // Phase "stage" (host side): each region is its task header, then the problem's arrays laid
  // out by problem_layout.hpp, written once into the launch parameters or the mapped input.
  auto* input = plan.inline_input ? m.inline_regions.bytes : static_cast<unsigned char*>(m.input.host);
  m.tasks.resize(count);
  int first_group = 0, partial_controls = 0, output_controls = 0, cost_offset = 0;
  for (int i = 0; i < count; ++i) {
    const core::RolloutProblem& src = *items[i].problem;
    DroneTask& t = m.tasks[i];
    t = DroneTask{};
    t.problem = src;
    t.problem.nominal = nullptr;  // bound on the device from the layout
    t.problem.reference = nullptr;
    t.problem.waypoints = nullptr;
    t.problem.obstacles = nullptr;
    t.problem.waypoint_count = travellingWaypoints(src.waypoint_count);
    t.layout = droneRegion(problemDims(src));
    t.blocks = (src.rollouts + plan.rollouts_per_block - 1) / plan.rollouts_per_block;
    t.groups = (src.rollouts + cuda::kSplitRollouts - 1) / cuda::kSplitRollouts;
    t.first_group = first_group;
    t.partial_controls = partial_controls;
    t.output_controls = output_controls;
    t.stats_index = i;
    t.cost_offset = cost_offset;
    unsigned char* region = input + plan.stride * i;
    std::memcpy(region, &t, sizeof t);
    packProblemArrays(src, t.layout.arrays, region + t.layout.arrays_at);
    first_group += t.groups;
    partial_controls += t.groups * src.horizon_steps;
    output_controls += src.horizon_steps;
    cost_offset += src.rollouts;
  }

  // Write-combined stores may sit in the CPU's buffers; drain them before the device reads.
#if defined(__x86_64__)
  _mm_sfence();
#else
  std::atomic_thread_fence(std::memory_order_seq_cst);
#endif

  // Phase "launch": one kernel over (blocks per drone, drones).
  const dim3 grid(plan.max_blocks, count);
  auto* output = static_cast<unsigned char*>(m.output.host);
  auto* output_device = static_cast<unsigned char*>(m.output.device);
  const size_t stats_at = sizeof(OutputHeader), controls_at = stats_at + sizeof(DroneStats) * count;
  auto* bookkeeping = static_cast<Bookkeeping*>(m.bookkeeping.ptr);
  BatchArgs args{};
  args.regions = static_cast<const unsigned char*>(plan.copy_input ? m.input_copy.ptr : m.input.device);
  args.region_stride = static_cast<int>(plan.stride);
  args.drones = count;
  args.partials = static_cast<BlockPartial*>(m.partials.ptr);
  args.partial_controls = static_cast<core::Control*>(m.partial_controls.ptr);
  args.drone_counters = static_cast<unsigned*>(m.counters.ptr);
  args.finished_blocks = &bookkeeping->finished_blocks;
  args.start_ns = &bookkeeping->start_ns;
  args.phase_end = bookkeeping->phase_end;
  args.header = reinterpret_cast<OutputHeader*>(output_device);
  args.stats = reinterpret_cast<DroneStats*>(output_device + stats_at);
  args.controls = reinterpret_cast<core::Control*>(output_device + controls_at);
  args.costs = plan.want_costs ? static_cast<float*>(m.cost_copy.device) : nullptr;
  args.sequence = ++m.sequence;
  args.stored_inputs_at = static_cast<int>(plan.stored_inputs_at);
  args.stored_row = plan.stored_row;
  args.split_states_at = static_cast<int>(plan.split_states_at);
  args.inline_input = plan.inline_input ? 1 : 0;

  try {
    if (plan.copy_input)
      check(cudaMemcpyAsync(m.input_copy.ptr, m.input.host, plan.stride * count, cudaMemcpyHostToDevice, m.stream),
            "copy to device");
    const bool stored = plan.stored_row > 0;
    switch (threads) {
      case 32:
        launch<32>(stored, plan.split, grid, plan.shared_bytes, m.stream, args, m.inline_regions, m.opted_in);
        break;
      case 64:
        launch<64>(stored, plan.split, grid, plan.shared_bytes, m.stream, args, m.inline_regions, m.opted_in);
        break;
      default:
        launch<128>(stored, plan.split, grid, plan.shared_bytes, m.stream, args, m.inline_regions, m.opted_in);
        break;
    }
    check(cudaGetLastError(), "batch kernel launch");
    // Phase "wait", the one wait of the iteration: the kernel's last block writes the sequence
    // number after the results. Spinning on it answers as soon as the results land; the stream
    // is asked now and then so that a failed kernel surfaces as an error instead of a hang.
    const auto* header = reinterpret_cast<const OutputHeader*>(output);
    const auto deadline = std::chrono::steady_clock::now() + kBatchTimeout;
    for (unsigned spins = 1; __atomic_load_n(&header->sequence, __ATOMIC_ACQUIRE) != args.sequence; ++spins) {
      if (spins % 1024 != 0) continue;
      const cudaError_t e = cudaStreamQuery(m.stream);
      if (e == cudaSuccess && __atomic_load_n(&header->sequence, __ATOMIC_ACQUIRE) != args.sequence)
        throw std::runtime_error("CUDA batch: the kernel finished without publishing its results");
      if (e != cudaSuccess && e != cudaErrorNotReady) check(e, "batch kernel");
      if (std::chrono::steady_clock::now() > deadline) throw std::runtime_error("CUDA batch: no result within 10 s");
    }
  } catch (...) {
    m.in_doubt = true;  // the kernel may still run, its counters half counted
    throw;
  }

  // Phase "results": timing, then each drone's nominal, statistics and costs.
  const auto* header = reinterpret_cast<const OutputHeader*>(output);
  m.timing.gpu_s = static_cast<double>(header->device_ns) * 1e-9;
  m.timing.drones = count;
  m.timing.split = plan.split;
  m.timing.inline_input = plan.inline_input;
  m.timing.copy_input = plan.copy_input;
  m.timing.staged_s = static_cast<double>(header->phase_ns[cuda::kStaged]) * 1e-9;
  m.timing.rolled_out_s = static_cast<double>(header->phase_ns[cuda::kRolledOut]) * 1e-9;
  m.timing.combined_s = static_cast<double>(header->phase_ns[cuda::kCombined]) * 1e-9;
  const auto* stats = reinterpret_cast<const DroneStats*>(output + stats_at);
  const auto* controls = reinterpret_cast<const core::Control*>(output + controls_at);
  for (int i = 0; i < count; ++i) {
    const DroneTask& t = m.tasks[i];
    std::memcpy(items[i].updated_nominal, controls + t.output_controls,
                sizeof(core::Control) * t.problem.horizon_steps);
    if (items[i].stats != nullptr) {
      const DroneStats& st = stats[i];
      items[i].stats->weights.min_cost = st.min_cost;
      items[i].stats->weights.normalizer = st.normalizer;
      items[i].stats->weights.effective_samples = st.effective_samples;
      items[i].stats->weights.best_rollout = st.best_rollout;
      items[i].stats->nominal_cost = st.nominal_cost;
    }
    if (items[i].costs != nullptr)
      std::memcpy(items[i].costs, static_cast<const float*>(m.cost_copy.host) + t.cost_offset,
                  sizeof(float) * t.problem.rollouts);
  }
}

}  // namespace mppi
