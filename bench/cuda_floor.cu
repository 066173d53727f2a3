#include <cuda_pipeline_primitives.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include "core/rollout.hpp"
#include "bench/cuda_floor.hpp"

namespace mppi::bench {
namespace {

__global__ void emptyKernel() {}

__global__ void flagKernel(volatile unsigned* flag, unsigned value) {
  __threadfence_system();
  *flag = value;
}

/// Every block pulls `bytes` of mapped host memory into shared memory (all copies in flight),
/// as the batch kernel does with MPPI_CUDA_INPUT=mapped; the last block to finish publishes the flag.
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

enum class ChainPart { kRollout, kNoise, kDynamics };

/// The chain as the backend runs it (inputs staged in shared memory, one warp), timed inside the
/// kernel so that launch and staging stay out: `timing` gets globaltimer ns and SM cycles.
template <ChainPart kPart>
__global__ void chainKernel(core::RolloutProblem p, float* out, unsigned long long* timing) {
  extern __shared__ __align__(16) unsigned char staged[];
  auto* nominal = reinterpret_cast<core::Control*>(staged);
  auto* reference = reinterpret_cast<core::State*>(nominal + p.horizon_steps);
  for (int j = threadIdx.x; j < p.horizon_steps; j += blockDim.x) {
    nominal[j] = p.nominal[j];
    reference[j] = p.reference[j];
  }
  __syncthreads();
  p.nominal = nominal;
  p.reference = reference;
  unsigned long long t0, t1;
  asm volatile("mov.u64 %0, %%globaltimer;" : "=l"(t0));
  const long long c0 = clock64();
  float r = 0.0f;
  if (kPart == ChainPart::kRollout) r = core::rollout(p, threadIdx.x, nullptr);
  if (kPart == ChainPart::kNoise)
    for (int j = 0; j < p.horizon_steps; ++j) {
      const core::Control u = core::perturbedControl(p, threadIdx.x, j);
      r += u.thrust + u.body_rate.x + u.body_rate.y + u.body_rate.z;
    }
  if (kPart == ChainPart::kDynamics) {  // core::step alone: the nominal inputs, no noise, no costs
    core::State x = p.initial_state;
    for (int j = 0; j < p.horizon_steps; ++j) x = core::step(p.model, x, p.nominal[j], p.dt);
    r = x.position.z + x.orientation.x;
  }
  out[threadIdx.x] = r;
  __syncwarp();
  const long long c1 = clock64();
  asm volatile("mov.u64 %0, %%globaltimer;" : "=l"(t1));
  if (threadIdx.x == 0) {
    timing[0] = t1 - t0;
    timing[1] = static_cast<unsigned long long>(c1 - c0);
  }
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
  p.horizon_steps = horizon;
  p.noise_std = {2.0f, {1.87f, 1.87f, 1.22f}};
  unsigned long long* d_timing;
  cudaMalloc(&d_timing, 2 * sizeof(unsigned long long));
  // In-kernel time of one warp's chain, median of 1000 after 200 warm-up; the SM clock from the
  // same runs (cycles / ns).
  auto chain_time = [&](auto launch_once, double* ghz) {
    std::vector<double> ns, cycles;
    for (int i = 0; i < 1200; ++i) {
      launch_once();
      unsigned long long t[2];
      cudaMemcpy(t, d_timing, sizeof t, cudaMemcpyDeviceToHost);
      if (i >= 200) {
        ns.push_back(static_cast<double>(t[0]));
        cycles.push_back(static_cast<double>(t[1]));
      }
    }
    if (ghz != nullptr) *ghz = median(cycles) / median(ns);
    return median(ns) * 1e-3;
  };
  const size_t staged = (sizeof(core::Control) + sizeof(core::State)) * horizon;
  f.chain_us = chain_time([&] { chainKernel<ChainPart::kRollout><<<1, 32, staged, s>>>(p, d_out, d_timing); }, &f.sm_ghz);
  f.noise_chain_us = chain_time([&] { chainKernel<ChainPart::kNoise><<<1, 32, staged, s>>>(p, d_out, d_timing); }, nullptr);
  f.dynamics_chain_us =
      chain_time([&] { chainKernel<ChainPart::kDynamics><<<1, 32, staged, s>>>(p, d_out, d_timing); }, nullptr);
  cudaFree(d_timing);
  cudaFree(d_nominal);
  cudaFree(d_reference);
  cudaFree(d_out);
  cudaFree(dev);
  cudaFreeHost(host);
  cudaStreamDestroy(s);
  return f;
}

}  // namespace mppi::bench
