// CUDA implementation of CudaBatchRunner: the rollouts and costs come from core/rollout.hpp,
// the same functions the CPU backend runs, compiled here for the device.
#include <cuda_runtime.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <tuple>
#include <stdexcept>
#include <string>

#include "core/rollout.hpp"
#include "cuda_batch_runner.hpp"

namespace mppi {
namespace {

void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw std::runtime_error(std::string("CUDA ") + what + ": " + cudaGetErrorString(e));
}

/// One drone's work as the kernels see it; the problem's pointers are device addresses.
struct DeviceTask {
  core::RolloutProblem problem;
  int rollouts;
  float lambda;
  int cost_offset;    ///< into the cost and weight arrays
  int output_offset;  ///< into the output controls
};

struct DeviceStats {
  float min_cost;
  float normalizer;
  float effective_samples;
  float nominal_cost;
  int best_rollout;
  int pad[3];
};

constexpr int kRolloutBlock = 32;  // one warp a block: K = 512 spreads over 16 SMs, not 2
constexpr int kUpdateBlock = 256;
constexpr int kMaxCompact = 1024;  // non-zero weights kept in shared memory for the update

size_t align16(size_t n) { return (n + 15) & ~size_t{15}; }

/// Copies `bytes` (a multiple of 4) from global to shared memory, one word per thread.
__device__ void copyWords(const void* src, void* dst, size_t bytes) {
  const int* s = static_cast<const int*>(src);
  int* d = static_cast<int*>(dst);
  for (int i = threadIdx.x; i < static_cast<int>(bytes / sizeof(int)); i += blockDim.x) d[i] = s[i];
}

/// Copies the task's problem into shared memory (one word per thread); every thread then reads
/// the model and weights from there instead of global memory.
__device__ void loadProblem(const DeviceTask& task, core::RolloutProblem* shared) {
  const int* src = reinterpret_cast<const int*>(&task.problem);
  int* dst = reinterpret_cast<int*>(shared);
  for (int i = threadIdx.x; i < static_cast<int>(sizeof(core::RolloutProblem) / sizeof(int)); i += blockDim.x) dst[i] = src[i];
}

__device__ __forceinline__ float warpSum(float v) {
  for (int o = 16; o > 0; o >>= 1) v += __shfl_xor_sync(0xffffffffu, v, o);
  return v;
}

/// Rollouts and costs, one thread per rollout. The block first stages everything the rollouts
/// read every step (the problem, the nominal sequence, the reference, the rewarded waypoints and
/// the obstacles) in shared memory, so the sequential RK4 chain never waits on global memory.
__global__ void __launch_bounds__(kRolloutBlock) rolloutKernel(const DeviceTask* tasks, float* costs) {
  __shared__ __align__(16) unsigned char raw[sizeof(core::RolloutProblem)];
  extern __shared__ __align__(16) unsigned char staged[];
  auto* p = reinterpret_cast<core::RolloutProblem*>(raw);
  const DeviceTask& task = tasks[blockIdx.y];
  const int k = blockIdx.x * kRolloutBlock + threadIdx.x;
  if (blockIdx.x * kRolloutBlock >= task.rollouts) return;  // whole block beyond this drone's K
  loadProblem(task, p);
  const core::RolloutProblem& g = task.problem;
  const int n = g.horizon;
  const int w = g.waypoint_count < core::kRewardedWaypoints ? g.waypoint_count : core::kRewardedWaypoints;
  auto* nominal = reinterpret_cast<core::Control*>(staged);
  auto* reference = reinterpret_cast<core::State*>(nominal + n);
  auto* waypoints = reinterpret_cast<core::Vec3*>(reference + n);
  auto* obstacles = reinterpret_cast<core::Cylinder*>(waypoints + w);
  copyWords(g.nominal, nominal, sizeof(core::Control) * n);
  copyWords(g.reference, reference, sizeof(core::State) * n);
  copyWords(g.waypoints, waypoints, sizeof(core::Vec3) * w);
  copyWords(g.obstacles, obstacles, sizeof(core::Cylinder) * g.obstacle_count);
  __syncthreads();
  if (threadIdx.x == 0) {
    p->nominal = nominal;
    p->reference = reference;
    p->waypoints = waypoints;
    p->obstacles = obstacles;
  }
  __syncthreads();
  if (k < task.rollouts) costs[task.cost_offset + k] = core::rollout(*p, static_cast<std::uint32_t>(k), nullptr);
}

/// Shared memory the rollout kernel stages for one drone.
size_t stagedBytes(const core::RolloutProblem& p) {
  const int w = p.waypoint_count < core::kRewardedWaypoints ? p.waypoint_count : core::kRewardedWaypoints;
  return sizeof(core::Control) * p.horizon + sizeof(core::State) * p.horizon + sizeof(core::Vec3) * w +
         sizeof(core::Cylinder) * p.obstacle_count;
}

/// Per drone: min and argmin of the costs, weights (Eq. 2.7), and the weighted average of the
/// clamped inputs with the noise regenerated from its counter (Eq. 2.9), by kThreads threads.
template <int kThreads>
__device__ void updateDrone(const DeviceTask& task, const core::RolloutProblem* p, const float* costs, float* weights,
                            core::Control* out, DeviceStats* stats) {
  constexpr int kWarps = kThreads / 32;
  __shared__ float red_cost[kWarps];
  __shared__ int red_arg[kWarps];
  __shared__ float red_sum[kWarps], red_sq[kWarps];
  __shared__ int compact_count;
  __shared__ int compact_k[kMaxCompact];
  __shared__ float compact_w[kMaxCompact];
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  const float* c = costs + task.cost_offset;
  float* w = weights + task.cost_offset;
  const int K = task.rollouts;
  if (threadIdx.x == 0) compact_count = 0;

  // 1. rho = min cost (ties to the lower index, as on the CPU)
  float best = INFINITY;
  int arg = 0x7fffffff;
  for (int k = threadIdx.x; k < K; k += kThreads) {
    const float v = c[k];
    if (v < best) {
      best = v;
      arg = k;
    }
  }
  for (int o = 16; o > 0; o >>= 1) {
    const float ob = __shfl_xor_sync(0xffffffffu, best, o);
    const int oa = __shfl_xor_sync(0xffffffffu, arg, o);
    if (ob < best || (ob == best && oa < arg)) {
      best = ob;
      arg = oa;
    }
  }
  if (lane == 0) {
    red_cost[warp] = best;
    red_arg[warp] = arg;
  }
  __syncthreads();
  best = red_cost[0];
  arg = red_arg[0];
  for (int i = 1; i < kWarps; ++i)
    if (red_cost[i] < best || (red_cost[i] == best && red_arg[i] < arg)) {
      best = red_cost[i];
      arg = red_arg[i];
    }

  // 2. unnormalized weights, eta and sum of squares; non-zero weights compacted for step 3
  float sum = 0.0f, sq = 0.0f;
  for (int k = threadIdx.x; k < K; k += kThreads) {
    const float v = c[k];
    const float wk = isfinite(v) ? core::unnormalizedWeight(v, best, task.lambda) : 0.0f;
    w[k] = wk;
    sum += wk;
    sq += wk * wk;
    if (wk > 0.0f) {
      const int slot = atomicAdd(&compact_count, 1);
      if (slot < kMaxCompact) {
        compact_k[slot] = k;
        compact_w[slot] = wk;
      }
    }
  }
  sum = warpSum(sum);
  sq = warpSum(sq);
  if (lane == 0) {
    red_sum[warp] = sum;
    red_sq[warp] = sq;
  }
  __syncthreads();
  float eta = 0.0f, eta_sq = 0.0f;
  for (int i = 0; i < kWarps; ++i) {
    eta += red_sum[i];
    eta_sq += red_sq[i];
  }
  const int compact = compact_count;
  const bool use_compact = compact <= kMaxCompact;
  const int entries = use_compact ? compact : K;

  // 3. one warp per step j: u_nom_j = sum_k w_k u_kj / eta
  const float inv_eta = 1.0f / eta;
  core::Control* u_out = out + task.output_offset;
  for (int j = warp; j < p->horizon; j += kWarps) {
    core::Control acc{0.0f, {}};
    for (int e = lane; e < entries; e += 32) {
      const int k = use_compact ? compact_k[e] : e;
      const float wk = use_compact ? compact_w[e] : w[e];
      if (wk > 0.0f) acc = acc + wk * core::perturbedControl(*p, static_cast<std::uint32_t>(k), j);
    }
    acc.thrust = warpSum(acc.thrust);
    acc.body_rate.x = warpSum(acc.body_rate.x);
    acc.body_rate.y = warpSum(acc.body_rate.y);
    acc.body_rate.z = warpSum(acc.body_rate.z);
    if (lane == 0) u_out[j] = inv_eta * acc;
  }
  if (threadIdx.x == 0) {
    DeviceStats st{};
    st.min_cost = best;
    st.normalizer = eta;
    st.effective_samples = eta * eta / eta_sq;
    st.nominal_cost = c[0];
    st.best_rollout = arg;
    *stats = st;
  }
}

__global__ void __launch_bounds__(kUpdateBlock) updateKernel(const DeviceTask* tasks, const float* costs,
                                                             float* weights, core::Control* out, DeviceStats* stats) {
  __shared__ __align__(16) unsigned char raw[sizeof(core::RolloutProblem)];
  auto* p = reinterpret_cast<core::RolloutProblem*>(raw);
  const DeviceTask& task = tasks[blockIdx.x];
  loadProblem(task, p);
  __syncthreads();
  updateDrone<kUpdateBlock>(task, p, costs, weights, out, stats + blockIdx.x);
}

/// Grows a device buffer (and its pinned host mirror) only when the request exceeds it.
struct Buffer {
  void* device = nullptr;
  void* host = nullptr;
  size_t capacity = 0;
  void ensure(size_t bytes, bool with_host) {
    if (bytes <= capacity) return;
    bytes = std::max(bytes, capacity * 2);
    if (device) check(cudaFree(device), "cudaFree");
    if (host) check(cudaFreeHost(host), "cudaFreeHost");
    device = host = nullptr;
    check(cudaMalloc(&device, bytes), "cudaMalloc");
    if (with_host) check(cudaMallocHost(&host, bytes), "cudaMallocHost");
    capacity = bytes;
  }
  ~Buffer() {
    if (device) cudaFree(device);
    if (host) cudaFreeHost(host);
  }
};

/// What a captured graph depends on: the batch's shape and the buffers it reads and writes.
struct GraphKey {
  int drones;
  int blocks_x;
  size_t staged, in_bytes, out_bytes;
  long cost_copy;  ///< -1: no cost copy
  const void *in, *out, *costs, *weights, *cost_host;
  bool operator<(const GraphKey& o) const {
    return std::tie(drones, blocks_x, staged, in_bytes, out_bytes, cost_copy, in, out, costs, weights, cost_host) <
           std::tie(o.drones, o.blocks_x, o.staged, o.in_bytes, o.out_bytes, o.cost_copy, o.in, o.out, o.costs, o.weights,
                    o.cost_host);
  }
};
constexpr size_t kMaxGraphs = 256;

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
  cudaEvent_t start = nullptr, stop = nullptr;
  Buffer input;    ///< tasks followed by every problem's arrays
  Buffer output;   ///< controls followed by stats
  Buffer costs;    ///< device only
  Buffer weights;  ///< device only
  Buffer cost_copy;  ///< pinned host copy of the costs, when asked for
  BatchTiming timing;
  bool use_graphs = false;
  std::map<GraphKey, cudaGraphExec_t> graphs;  ///< one per batch shape (buffers and sizes)
  void clearGraphs() {
    for (auto& [key, exec] : graphs) cudaGraphExecDestroy(exec);
    graphs.clear();
  }
};

CudaBatchRunner::CudaBatchRunner() : impl_(std::make_unique<Impl>()) {
  impl_->device = probeCudaDevice();
  if (!impl_->device.available) throw std::runtime_error(impl_->device.description);
  check(cudaSetDevice(0), "cudaSetDevice");
  check(cudaStreamCreateWithFlags(&impl_->stream, cudaStreamNonBlocking), "cudaStreamCreate");
  check(cudaEventCreate(&impl_->start), "cudaEventCreate");
  check(cudaEventCreate(&impl_->stop), "cudaEventCreate");
  const char* graphs = std::getenv("MPPI_CUDA_GRAPHS");
  impl_->use_graphs = graphs != nullptr && std::string(graphs) == "1";
  reserve(1, 512, 40, 16, 16);
}

CudaBatchRunner::~CudaBatchRunner() {
  if (!impl_) return;
  cudaStreamSynchronize(impl_->stream);
  impl_->clearGraphs();
  cudaEventDestroy(impl_->start);
  cudaEventDestroy(impl_->stop);
  cudaStreamDestroy(impl_->stream);
}

const CudaDeviceInfo& CudaBatchRunner::device() const { return impl_->device; }
BatchTiming CudaBatchRunner::lastTiming() const { return impl_->timing; }

void CudaBatchRunner::reserve(int drones, long rollouts, long horizon_steps, long waypoints, long obstacles) {
  const size_t in = align16(sizeof(DeviceTask) * drones) +
                    static_cast<size_t>(drones) * 4 * 16 +  // alignment slack per array
                    sizeof(core::Control) * horizon_steps + sizeof(core::State) * horizon_steps +
                    sizeof(core::Vec3) * waypoints + sizeof(core::Cylinder) * obstacles;
  impl_->input.ensure(in, true);
  impl_->output.ensure(sizeof(core::Control) * horizon_steps + sizeof(DeviceStats) * drones + 16, true);
  impl_->costs.ensure(sizeof(float) * rollouts, false);
  impl_->weights.ensure(sizeof(float) * rollouts, false);
}

void CudaBatchRunner::run(BatchItem* items, int count) {
  if (count <= 0) return;
  Impl& m = *impl_;
  // Layout and sizes first, so that every buffer is large enough before anything is written.
  long total_k = 0, total_n = 0, total_w = 0, total_o = 0;
  int max_k = 0;
  for (int i = 0; i < count; ++i) {
    const auto& p = *items[i].problem;
    total_k += items[i].rollouts;
    total_n += p.horizon;
    total_w += p.waypoint_count;
    total_o += p.obstacle_count;
    max_k = std::max(max_k, items[i].rollouts);
  }
  reserve(count, total_k, total_n, total_w, total_o);
  const bool want_costs = std::any_of(items, items + count, [](const BatchItem& b) { return b.costs != nullptr; });
  if (want_costs) m.cost_copy.ensure(sizeof(float) * total_k, true);

  auto* host_in = static_cast<unsigned char*>(m.input.host);
  auto* dev_in = static_cast<unsigned char*>(m.input.device);
  auto* tasks = reinterpret_cast<DeviceTask*>(host_in);
  size_t offset = align16(sizeof(DeviceTask) * count);
  auto place = [&](const void* src, size_t bytes) -> const void* {
    if (bytes == 0 || src == nullptr) return nullptr;
    std::memcpy(host_in + offset, src, bytes);
    const void* device_address = dev_in + offset;
    offset = align16(offset + bytes);
    return device_address;
  };
  int cost_offset = 0, output_offset = 0;
  for (int i = 0; i < count; ++i) {
    const auto& src = *items[i].problem;
    DeviceTask t;
    t.problem = src;
    t.problem.nominal = static_cast<const core::Control*>(place(src.nominal, sizeof(core::Control) * src.horizon));
    t.problem.reference = static_cast<const core::State*>(place(src.reference, sizeof(core::State) * src.horizon));
    t.problem.waypoints = static_cast<const core::Vec3*>(place(src.waypoints, sizeof(core::Vec3) * src.waypoint_count));
    t.problem.obstacles =
        static_cast<const core::Cylinder*>(place(src.obstacles, sizeof(core::Cylinder) * src.obstacle_count));
    t.rollouts = items[i].rollouts;
    t.lambda = items[i].lambda;
    t.cost_offset = cost_offset;
    t.output_offset = output_offset;
    tasks[i] = t;
    cost_offset += items[i].rollouts;
    output_offset += src.horizon;
  }

  auto* dev_out_controls = static_cast<core::Control*>(m.output.device);
  const size_t stats_offset = align16(sizeof(core::Control) * output_offset);
  auto* dev_stats = reinterpret_cast<DeviceStats*>(static_cast<unsigned char*>(m.output.device) + stats_offset);
  const size_t out_bytes = stats_offset + sizeof(DeviceStats) * count;

  const dim3 grid((max_k + kRolloutBlock - 1) / kRolloutBlock, count);
  size_t staged = 0;
  for (int i = 0; i < count; ++i) staged = std::max(staged, stagedBytes(*items[i].problem));
  if (staged > 48 * 1024) throw std::runtime_error("CUDA batch: a problem needs more than 48 KB of shared memory");
  // The four operations of a batch. With MPPI_CUDA_GRAPHS=1 they are captured once per batch
  // shape as a CUDA graph and replayed; on an H100 that was slower (K=512, N=20: 47.8 us median
  // with graphs, 45.9 us without; device time 46.8 vs 35.7 us), so plain launches are the default.
  auto enqueue = [&] {
    check(cudaMemcpyAsync(dev_in, host_in, offset, cudaMemcpyHostToDevice, m.stream), "copy to device");
    rolloutKernel<<<grid, kRolloutBlock, staged, m.stream>>>(reinterpret_cast<const DeviceTask*>(dev_in),
                                                             static_cast<float*>(m.costs.device));
    check(cudaGetLastError(), "rollout kernel launch");
    updateKernel<<<count, kUpdateBlock, 0, m.stream>>>(reinterpret_cast<const DeviceTask*>(dev_in),
                                                       static_cast<const float*>(m.costs.device),
                                                       static_cast<float*>(m.weights.device), dev_out_controls, dev_stats);
    check(cudaGetLastError(), "update kernel launch");
    check(cudaMemcpyAsync(m.output.host, m.output.device, out_bytes, cudaMemcpyDeviceToHost, m.stream), "copy to host");
    if (want_costs)
      check(cudaMemcpyAsync(m.cost_copy.host, m.costs.device, sizeof(float) * total_k, cudaMemcpyDeviceToHost, m.stream),
            "copy costs to host");
  };
  check(cudaEventRecord(m.start, m.stream), "cudaEventRecord");
  if (m.use_graphs) {
    const GraphKey key{count, static_cast<int>(grid.x), staged, offset, out_bytes, want_costs ? total_k : -1,
                       m.input.device, m.output.device, m.costs.device, m.weights.device, m.cost_copy.host};
    auto it = m.graphs.find(key);
    if (it == m.graphs.end()) {
      if (m.graphs.size() >= kMaxGraphs) m.clearGraphs();
      cudaGraph_t graph = nullptr;
      check(cudaStreamBeginCapture(m.stream, cudaStreamCaptureModeThreadLocal), "begin capture");
      enqueue();
      check(cudaStreamEndCapture(m.stream, &graph), "end capture");
      cudaGraphExec_t exec = nullptr;
      check(cudaGraphInstantiate(&exec, graph, 0), "instantiate graph");
      cudaGraphDestroy(graph);
      it = m.graphs.emplace(key, exec).first;
    }
    check(cudaGraphLaunch(it->second, m.stream), "graph launch");
  } else {
    enqueue();
  }
  check(cudaEventRecord(m.stop, m.stream), "cudaEventRecord");
  check(cudaStreamSynchronize(m.stream), "batch");

  float ms = 0.0f;
  check(cudaEventElapsedTime(&ms, m.start, m.stop), "cudaEventElapsedTime");
  m.timing = {ms * 1e-3, count};

  const auto* host_controls = static_cast<const core::Control*>(m.output.host);
  const auto* host_stats =
      reinterpret_cast<const DeviceStats*>(static_cast<const unsigned char*>(m.output.host) + stats_offset);
  for (int i = 0; i < count; ++i) {
    const int n = items[i].problem->horizon;
    std::memcpy(items[i].updated_nominal, host_controls + tasks[i].output_offset, sizeof(core::Control) * n);
    if (items[i].stats != nullptr) {
      const DeviceStats& s = host_stats[i];
      items[i].stats->weights.min_cost = s.min_cost;
      items[i].stats->weights.normalizer = s.normalizer;
      items[i].stats->weights.effective_samples = s.effective_samples;
      items[i].stats->weights.best_rollout = s.best_rollout;
      items[i].stats->nominal_cost = s.nominal_cost;
    }
    if (items[i].costs != nullptr)
      std::memcpy(items[i].costs, static_cast<const float*>(m.cost_copy.host) + tasks[i].cost_offset,
                  sizeof(float) * items[i].rollouts);
  }
}

}  // namespace mppi
