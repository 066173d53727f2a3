#include <cuda_pipeline_primitives.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include "core/rollout.hpp"
#include "cuda_floor.hpp"

namespace mppi::bench {
namespace {

__global__ void emptyKernel() {}

__global__ void flagKernel(volatile unsigned* flag, unsigned value) {
  __threadfence_system();
  *flag = value;
}

/// Every block pulls `bytes` of mapped host memory into shared memory (all copies in flight),
/// as the batch kernel does, and the last block to finish publishes the flag.
__global__ void mappedReadKernel(const unsigned char* src, int bytes, unsigned* counter, volatile unsigned* flag,
                                 unsigned value) {
  extern __shared__ __align__(16) unsigned char staged[];
  for (int i = threadIdx.x; i < bytes / 16; i += blockDim.x) __pipeline_memcpy_async(staged + 16 * i, src + 16 * i, 16);
  __pipeline_commit();
  __pipeline_wait_prior(0);
  __syncthreads();
  if (threadIdx.x == 0 && atomicAdd(counter, 1u) == gridDim.x - 1) {
    atomicExch(counter, 0u);
    __threadfence_system();
    *flag = value + staged[bytes - 1] * 0u;
  }
}

/// The rollout's state chain alone: core::step with a fixed input, no noise and no costs.
__global__ void dynamicsChainKernel(core::DroneModel m, core::Control u, int horizon, float dt, float* out) {
  core::State x;
  x.body_rate = {0.01f * threadIdx.x, 0.0f, 0.0f};
  for (int j = 0; j < horizon; ++j) x = core::step(m, x, u, dt);
  out[threadIdx.x] = x.position.z + x.orientation.x;
}

/// The rollout as it was before the next input was drawn ahead (the A/B reference for
/// core::rollout): the same terms, the noise drawn in the step that applies it.
__device__ float rolloutInOrder(const core::RolloutProblem& p, std::uint32_t k) {
  core::State x = p.initial_state;
  core::Control u_prev = p.previous_control;
  float cost = 0.0f;
  for (int j = 0; j < p.horizon; ++j) {
    const core::Control u = core::perturbedControl(p, k, j);
    cost += core::inputCost(p.weights.input, u, u_prev, p.model.hover_thrust);
    u_prev = u;
    x = core::step(p.model, x, u, p.dt);
    cost += core::trackingCost(p.weights.tracking, x, p.reference[j]);
    cost += core::obstacleCost(p.weights.obstacle, p.obstacles, p.obstacle_count, x.position);
  }
  return cost;
}

enum class ChainPart { kRollout, kRolloutInOrder, kNoise };

/// Launch-to-result time of `launch_once` (which enqueues work that ends by writing `value` to
/// the mapped flag), host spin on the flag, median over 2000 after 200 warm-up.
template <class Launch>
double flagRoundTrip(volatile unsigned* flag, Launch launch_once) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> t;
  for (unsigned i = 1; i <= 2200; ++i) {
    const auto t0 = Clock::now();
    launch_once(i);
    while (*flag != i) {
    }
    if (i > 200) t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

/// The chain as the backend runs it: inputs staged in shared memory, one warp.
template <ChainPart kPart>
__global__ void chainKernel(core::RolloutProblem p, float* out) {
  extern __shared__ __align__(16) unsigned char staged[];
  auto* nominal = reinterpret_cast<core::Control*>(staged);
  auto* reference = reinterpret_cast<core::State*>(nominal + p.horizon);
  for (int j = threadIdx.x; j < p.horizon; j += blockDim.x) {
    nominal[j] = p.nominal[j];
    reference[j] = p.reference[j];
  }
  __syncthreads();
  p.nominal = nominal;
  p.reference = reference;
  float r = 0.0f;
  if (kPart == ChainPart::kRollout) r = core::rollout(p, threadIdx.x, nullptr);
  if (kPart == ChainPart::kRolloutInOrder) r = rolloutInOrder(p, threadIdx.x);
  if (kPart == ChainPart::kNoise)
    for (int j = 0; j < p.horizon; ++j) {
      const core::Control u = core::perturbedControl(p, threadIdx.x, j);
      r += u.thrust + u.body_rate.x + u.body_rate.y + u.body_rate.z;
    }
  out[threadIdx.x] = r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

CudaFloor measureCudaFloor(const core::DroneModel& m, int horizon, int bytes) {
  CudaFloor f;
  int count = 0;
  if (cudaGetDeviceCount(&count) != cudaSuccess || count == 0) return f;
  cudaStream_t s;
  cudaStreamCreateWithFlags(&s, cudaStreamNonBlocking);
  using Clock = std::chrono::steady_clock;
  std::vector<double> t;
  for (int i = 0; i < 2200; ++i) {
    const auto t0 = Clock::now();
    emptyKernel<<<1, 32, 0, s>>>();
    cudaStreamSynchronize(s);
    if (i >= 200) t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  f.launch_sync_us = median(t);

  unsigned* flag = nullptr;
  cudaHostAlloc(&flag, sizeof(unsigned), cudaHostAllocMapped);
  *flag = 0;
  unsigned char* region = nullptr;
  const int region_bytes = (bytes + 15) / 16 * 16;
  cudaHostAlloc(&region, region_bytes, cudaHostAllocMapped | cudaHostAllocWriteCombined);
  std::memset(region, 1, region_bytes);
  unsigned* counter = nullptr;
  cudaMalloc(&counter, sizeof(unsigned));
  cudaMemset(counter, 0, sizeof(unsigned));
  f.launch_flag_us = flagRoundTrip(flag, [&](unsigned v) { flagKernel<<<1, 32, 0, s>>>(flag, v); });
  *flag = 0;
  f.mapped_read_us = flagRoundTrip(
      flag, [&](unsigned v) { mappedReadKernel<<<16, 32, region_bytes, s>>>(region, region_bytes, counter, flag, v); });
  cudaStreamSynchronize(s);
  cudaFreeHost(flag);
  cudaFreeHost(region);
  cudaFree(counter);

  void *host = nullptr, *dev = nullptr;
  cudaMallocHost(&host, bytes);
  cudaMalloc(&dev, bytes);
  t.clear();
  for (int i = 0; i < 2200; ++i) {
    const auto t0 = Clock::now();
    cudaMemcpyAsync(dev, host, bytes, cudaMemcpyHostToDevice, s);
    cudaMemcpyAsync(host, dev, bytes, cudaMemcpyDeviceToHost, s);
    cudaStreamSynchronize(s);
    if (i >= 200) t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  f.copies_us = median(t);

  // The chain: a hover problem, one warp, event-timed.
  std::vector<core::Control> nominal(horizon, core::hoverControl(m));
  std::vector<core::State> reference(horizon);
  core::Control* d_nominal;
  core::State* d_reference;
  float* d_out;
  cudaMalloc(&d_nominal, sizeof(core::Control) * horizon);
  cudaMalloc(&d_reference, sizeof(core::State) * horizon);
  cudaMalloc(&d_out, sizeof(float) * 32);
  cudaMemcpy(d_nominal, nominal.data(), sizeof(core::Control) * horizon, cudaMemcpyHostToDevice);
  cudaMemcpy(d_reference, reference.data(), sizeof(core::State) * horizon, cudaMemcpyHostToDevice);
  core::RolloutProblem p;
  p.model = m;
  p.nominal = d_nominal;
  p.reference = d_reference;
  p.horizon = horizon;
  p.noise_std = {2.0f, {1.87f, 1.87f, 1.22f}};
  cudaEvent_t e0, e1;
  cudaEventCreate(&e0);
  cudaEventCreate(&e1);
  // Device time of one warp running `kernel`, median of 1000 after 200 warm-up.
  auto event_time = [&](auto launch_once) {
    std::vector<double> times;
    for (int i = 0; i < 1200; ++i) {
      cudaEventRecord(e0, s);
      launch_once();
      cudaEventRecord(e1, s);
      cudaEventSynchronize(e1);
      float ms = 0.0f;
      cudaEventElapsedTime(&ms, e0, e1);
      if (i >= 200) times.push_back(ms * 1e3);
    }
    return median(times);
  };
  const size_t staged = (sizeof(core::Control) + sizeof(core::State)) * horizon;
  f.chain_us = event_time([&] { chainKernel<ChainPart::kRollout><<<1, 32, staged, s>>>(p, d_out); });
  f.chain_in_order_us = event_time([&] { chainKernel<ChainPart::kRolloutInOrder><<<1, 32, staged, s>>>(p, d_out); });
  f.noise_chain_us = event_time([&] { chainKernel<ChainPart::kNoise><<<1, 32, staged, s>>>(p, d_out); });
  f.dynamics_chain_us =
      event_time([&] { dynamicsChainKernel<<<1, 32, 0, s>>>(m, core::hoverControl(m), horizon, p.dt, d_out); });
  cudaFree(d_nominal);
  cudaFree(d_reference);
  cudaFree(d_out);
  cudaFree(dev);
  cudaFreeHost(host);
  cudaEventDestroy(e0);
  cudaEventDestroy(e1);
  cudaStreamDestroy(s);
  return f;
}

}  // namespace mppi::bench
