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

size_t align16(size_t n) { return (n + 15) & ~size_t{15}; }

int rewardedWaypoints(int count) { return std::min(count, core::kRewardedWaypoints); }

/// Where a drone's arrays sit in its region (byte offsets from the region's start).
struct RegionLayout {
  int nominal, reference, waypoints, obstacles, bytes;
};

RegionLayout regionLayout(int horizon, int waypoints, int obstacles) {
  RegionLayout l{};
  size_t at = align16(sizeof(DroneTask));
  l.nominal = static_cast<int>(at);
  at = align16(at + sizeof(core::Control) * horizon);
  l.reference = static_cast<int>(at);
  at = align16(at + sizeof(core::State) * horizon);
  l.waypoints = static_cast<int>(at);
  at = align16(at + sizeof(core::Vec3) * rewardedWaypoints(waypoints));
  l.obstacles = static_cast<int>(at);
  at = align16(at + sizeof(core::Cylinder) * obstacles);
  l.bytes = static_cast<int>(at);
  return l;
}

/// Threads a block. 128 = four warps, one on each of an SM's four schedulers, so each rollout
/// still has a scheduler to itself, and K = 512 makes 4 partials to combine instead of 16: on an
/// H100, K = 512, N = 20 took 27.3 us median against 27.7 (64) and 28.7 (32 threads, which put
/// one warp on each of 16 SMs). MPPI_CUDA_BLOCK_THREADS = 32 or 64 for comparison.
int blockThreadsFromEnvironment() {
  const char* v = std::getenv("MPPI_CUDA_BLOCK_THREADS");
  if (v == nullptr) return 128;
  const int t = std::atoi(v);
  if (t != 32 && t != 64 && t != 128) throw std::runtime_error("MPPI_CUDA_BLOCK_THREADS must be 32, 64 or 128");
  return t;
}

/// How the regions reach the kernel. auto: inside the launch's parameters when they fit
/// (cuda::kInlineBytes), else one host-to-device copy before the kernel. The kernel can also read
/// them straight from mapped host memory, which on an H200 cost more than the copy (docs/gpu.md).
/// MPPI_CUDA_INPUT = inline, copy or mapped forces one way (inline where it fits), for measurement.
enum class InputPath { kAuto, kMapped, kCopy };

InputPath inputPathFromEnvironment() {
  const char* v = std::getenv("MPPI_CUDA_INPUT");
  if (v == nullptr || std::string(v) == "auto" || std::string(v) == "inline") return InputPath::kAuto;
  if (std::string(v) == "mapped") return InputPath::kMapped;
  if (std::string(v) == "copy") return InputPath::kCopy;
  throw std::runtime_error("MPPI_CUDA_INPUT must be auto, inline, mapped or copy");
}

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
    const unsigned flags = cudaHostAllocMapped | (write_combined ? cudaHostAllocWriteCombined : 0u);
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

template <int kThreads, bool kInline>
void launch(const dim3& grid, size_t shared_bytes, cudaStream_t stream, const BatchArgs& args,
            const cuda::InlineRegions& inline_regions) {
  static size_t opted_in = 48 * 1024 - kStaticSharedSlack;  // under the default limit, static part included
  if (shared_bytes > opted_in) {
    check(cudaFuncSetAttribute(cuda::mppiBatchKernel<kThreads, kInline>, cudaFuncAttributeMaxDynamicSharedMemorySize,
                               static_cast<int>(shared_bytes)),
          "shared memory opt-in");
    opted_in = shared_bytes;
  }
  cuda::mppiBatchKernel<kThreads, kInline><<<grid, kThreads, shared_bytes, stream>>>(args, inline_regions);
}

template <int kThreads>
void launch(bool inline_input, const dim3& grid, size_t shared_bytes, cudaStream_t stream, const BatchArgs& args,
            const cuda::InlineRegions& inline_regions) {
  if (inline_input)
    launch<kThreads, true>(grid, shared_bytes, stream, args, inline_regions);
  else
    launch<kThreads, false>(grid, shared_bytes, stream, args, inline_regions);
}

}  // namespace

CudaDeviceInfo probeCudaDevice() {
  CudaDeviceInfo info;
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess || count == 0) {
    const bool no_driver = e == cudaErrorInsufficientDriver || e == cudaErrorNoDevice || count == 0;
    info.description = std::string("no usable CUDA device") + (no_driver ? " (no NVIDIA GPU or driver here)" : "") +
                       ": " + (e != cudaSuccess ? cudaGetErrorString(e) : "none found");
    return info;
  }
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, 0) != cudaSuccess) {
    info.description = "no usable CUDA device: cannot read device 0";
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
  cudaStream_t stream = nullptr;
  int block_threads = 128;
  InputPath input_path = InputPath::kAuto;
  size_t max_shared = 0;
  MappedBuffer input;    ///< the drones' regions, written by the host (write-combined)
  DeviceBuffer input_copy;  ///< the same, copied to the device for large grids
  MappedBuffer output;   ///< header, stats, new nominals
  MappedBuffer cost_copy;  ///< every rollout's cost, when asked for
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
  std::vector<DroneTask> tasks;  ///< host copy: the input buffer is write-combined, never read back
  cuda::InlineRegions inline_regions;  ///< the launch's parameter copy of small batches
};

CudaBatchRunner::CudaBatchRunner() : impl_(std::make_unique<Impl>()) {
  impl_->device = probeCudaDevice();
  if (!impl_->device.available) throw std::runtime_error(impl_->device.description);
  check(cudaSetDevice(0), "cudaSetDevice");
  check(cudaStreamCreateWithFlags(&impl_->stream, cudaStreamNonBlocking), "cudaStreamCreate");
  int max_shared = 0;
  check(cudaDeviceGetAttribute(&max_shared, cudaDevAttrMaxSharedMemoryPerBlockOptin, 0), "shared memory limit");
  impl_->max_shared = static_cast<size_t>(max_shared);
  impl_->block_threads = blockThreadsFromEnvironment();
  impl_->input_path = inputPathFromEnvironment();
  impl_->input.write_combined = true;
  reserve({1, 512, 40, 16});
}

CudaBatchRunner::~CudaBatchRunner() {
  if (!impl_) return;
  cudaStreamSynchronize(impl_->stream);
  cudaStreamDestroy(impl_->stream);
}

const CudaDeviceInfo& CudaBatchRunner::device() const { return impl_->device; }
BatchTiming CudaBatchRunner::lastTiming() const { return impl_->timing; }

void CudaBatchRunner::reserve(const BatchCapacity& c) {
  Impl& m = *impl_;
  m.settle();
  const int drones = std::max(c.drones, 1);
  const size_t stride = regionLayout(c.max_horizon, core::kRewardedWaypoints, c.max_obstacles).bytes;
  const size_t blocks = static_cast<size_t>(c.rollouts) / 32 + drones;  // 32: the smallest block
  m.input.ensure(stride * drones);
  m.input_copy.ensure(stride * drones);
  m.output.ensure(sizeof(OutputHeader) + sizeof(DroneStats) * drones + sizeof(core::Control) * drones * c.max_horizon);
  m.partials.ensure(sizeof(BlockPartial) * blocks);
  m.partial_controls.ensure(sizeof(core::Control) * blocks * c.max_horizon);
  if (m.counters.ensure(sizeof(unsigned) * drones)) m.needs_reset = true;
  if (m.bookkeeping.ensure(sizeof(Bookkeeping))) m.needs_reset = true;
}

void CudaBatchRunner::run(BatchItem* items, int count) {
  if (count <= 0) return;
  Impl& m = *impl_;
  m.settle();
  const int threads = m.block_threads;
  // Layout first, so that every buffer is large enough before anything is written.
  long total_k = 0, total_blocks = 0;
  int max_blocks = 0, max_horizon = 0, max_obstacles = 0;
  size_t stride = 0;
  for (int i = 0; i < count; ++i) {
    const auto& p = *items[i].problem;
    if (items[i].rollouts < 1 || p.horizon < 1) throw std::runtime_error("CUDA batch: a drone with no rollouts or steps");
    const int blocks = (items[i].rollouts + threads - 1) / threads;
    total_k += items[i].rollouts;
    total_blocks += blocks;
    max_blocks = std::max(max_blocks, blocks);
    max_horizon = std::max(max_horizon, p.horizon);
    max_obstacles = std::max(max_obstacles, p.obstacle_count);
    stride = std::max<size_t>(stride, regionLayout(p.horizon, p.waypoint_count, p.obstacle_count).bytes);
  }
  // The region, then per-warp sums over the horizon, then a scale and a best index per block.
  const size_t shared_bytes =
      stride + sizeof(core::Control) * (threads / 32) * max_horizon + (sizeof(float) + sizeof(int)) * max_blocks;
  if (total_k > INT_MAX || total_blocks * max_horizon > INT_MAX)
    throw std::runtime_error("CUDA batch: more than 2^31 rollouts or partial sums in one batch");
  if (shared_bytes + kStaticSharedSlack > m.max_shared)
    throw std::runtime_error("CUDA batch: a problem needs " + std::to_string(shared_bytes) + " bytes of shared memory, the device has " +
                             std::to_string(m.max_shared));
  // Covers this batch: its stride and block count are within what reserve() sizes for.
  reserve({count, total_k, max_horizon, max_obstacles});
  const bool want_costs = std::any_of(items, items + count, [](const BatchItem& b) { return b.costs != nullptr; });
  if (want_costs) m.cost_copy.ensure(sizeof(float) * total_k);

  if (m.needs_reset) {  // on the batch's own stream, so the kernel is ordered after it
    auto* bk = static_cast<Bookkeeping*>(m.bookkeeping.ptr);
    check(cudaMemsetAsync(m.counters.ptr, 0, m.counters.capacity, m.stream), "reset counters");
    check(cudaMemsetAsync(bk, 0, sizeof(Bookkeeping), m.stream), "reset bookkeeping");
    check(cudaMemsetAsync(&bk->start_ns, 0xff, sizeof bk->start_ns, m.stream), "reset start time");  // ULLONG_MAX
    m.needs_reset = false;
  }

  // The regions: the task, then the arrays, written once into the mapped input buffer.
  const size_t input_bytes = stride * count;
  const bool inline_input = m.input_path == InputPath::kAuto && input_bytes <= sizeof(cuda::InlineRegions);
  auto* input = inline_input ? m.inline_regions.bytes : static_cast<unsigned char*>(m.input.host);
  m.tasks.resize(count);
  int first_block = 0, partial_controls = 0, output_controls = 0, cost_offset = 0;
  for (int i = 0; i < count; ++i) {
    const auto& src = *items[i].problem;
    const RegionLayout l = regionLayout(src.horizon, src.waypoint_count, src.obstacle_count);
    DroneTask& t = m.tasks[i];
    t = DroneTask{};
    t.problem = src;
    t.problem.nominal = nullptr;  // rebuilt on the device from the offsets
    t.problem.reference = nullptr;
    t.problem.waypoints = nullptr;
    t.problem.obstacles = nullptr;
    t.problem.waypoint_count = rewardedWaypoints(src.waypoint_count);
    t.rollouts = items[i].rollouts;
    t.lambda = items[i].lambda;
    t.blocks = (items[i].rollouts + threads - 1) / threads;
    t.first_block = first_block;
    t.partial_controls = partial_controls;
    t.output_controls = output_controls;
    t.stats_index = i;
    t.cost_offset = cost_offset;
    t.nominal_offset = l.nominal;
    t.reference_offset = l.reference;
    t.waypoint_offset = l.waypoints;
    t.obstacle_offset = l.obstacles;
    unsigned char* region = input + stride * i;
    std::memcpy(region, &t, sizeof t);
    std::memcpy(region + l.nominal, src.nominal, sizeof(core::Control) * src.horizon);
    std::memcpy(region + l.reference, src.reference, sizeof(core::State) * src.horizon);
    if (t.problem.waypoint_count > 0)
      std::memcpy(region + l.waypoints, src.waypoints, sizeof(core::Vec3) * t.problem.waypoint_count);
    if (src.obstacle_count > 0) std::memcpy(region + l.obstacles, src.obstacles, sizeof(core::Cylinder) * src.obstacle_count);
    first_block += t.blocks;
    partial_controls += t.blocks * src.horizon;
    output_controls += src.horizon;
    cost_offset += items[i].rollouts;
  }

  // Write-combined stores may sit in the CPU's buffers; drain them before the device reads.
#if defined(__x86_64__)
  _mm_sfence();
#else
  std::atomic_thread_fence(std::memory_order_seq_cst);
#endif

  const dim3 grid(max_blocks, count);
  const bool copy_input = m.input_path == InputPath::kCopy || (m.input_path == InputPath::kAuto && !inline_input);
  auto* output = static_cast<unsigned char*>(m.output.host);
  auto* output_device = static_cast<unsigned char*>(m.output.device);
  const size_t stats_at = sizeof(OutputHeader), controls_at = stats_at + sizeof(DroneStats) * count;
  auto* bookkeeping = static_cast<Bookkeeping*>(m.bookkeeping.ptr);
  BatchArgs args{};
  args.regions = static_cast<const unsigned char*>(copy_input ? m.input_copy.ptr : m.input.device);
  args.region_stride = static_cast<int>(stride);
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
  args.costs = want_costs ? static_cast<float*>(m.cost_copy.device) : nullptr;
  args.sequence = ++m.sequence;

  try {
    if (copy_input)
      check(cudaMemcpyAsync(m.input_copy.ptr, m.input.host, input_bytes, cudaMemcpyHostToDevice, m.stream), "copy to device");
    switch (threads) {
      case 32: launch<32>(inline_input, grid, shared_bytes, m.stream, args, m.inline_regions); break;
      case 64: launch<64>(inline_input, grid, shared_bytes, m.stream, args, m.inline_regions); break;
      default: launch<128>(inline_input, grid, shared_bytes, m.stream, args, m.inline_regions); break;
    }
    check(cudaGetLastError(), "batch kernel launch");
    // The one wait of the iteration: the kernel's last block writes the sequence number after
    // the results. Spinning on it answers as soon as the results land; the stream is asked now
    // and then so that a failed kernel surfaces as an error instead of a hang.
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

  const auto* header = reinterpret_cast<const OutputHeader*>(output);
  m.timing.gpu_s = static_cast<double>(header->device_ns) * 1e-9;
  m.timing.drones = count;
  m.timing.staged_s = static_cast<double>(header->phase_ns[cuda::kStaged]) * 1e-9;
  m.timing.rolled_out_s = static_cast<double>(header->phase_ns[cuda::kRolledOut]) * 1e-9;
  m.timing.combined_s = static_cast<double>(header->phase_ns[cuda::kCombined]) * 1e-9;
  const auto* stats = reinterpret_cast<const DroneStats*>(output + stats_at);
  const auto* controls = reinterpret_cast<const core::Control*>(output + controls_at);
  for (int i = 0; i < count; ++i) {
    const DroneTask& t = m.tasks[i];
    std::memcpy(items[i].updated_nominal, controls + t.output_controls, sizeof(core::Control) * t.problem.horizon);
    if (items[i].stats != nullptr) {
      const DroneStats& s = stats[i];
      items[i].stats->weights.min_cost = s.min_cost;
      items[i].stats->weights.normalizer = s.normalizer;
      items[i].stats->weights.effective_samples = s.effective_samples;
      items[i].stats->weights.best_rollout = s.best_rollout;
      items[i].stats->nominal_cost = s.nominal_cost;
    }
    if (items[i].costs != nullptr)
      std::memcpy(items[i].costs, static_cast<const float*>(m.cost_copy.host) + t.cost_offset, sizeof(float) * t.rollouts);
  }
}

}  // namespace mppi
