#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "core/rollout.hpp"
#include "cuda_floor.hpp"

namespace mppi::bench {
namespace {

__global__ void emptyKernel() {}

/// The chain as the backend runs it: inputs staged in shared memory, one warp.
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
  out[threadIdx.x] = core::rollout(p, threadIdx.x, nullptr);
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
  t.clear();
  for (int i = 0; i < 1200; ++i) {
    cudaEventRecord(e0, s);
    chainKernel<<<1, 32, (sizeof(core::Control) + sizeof(core::State)) * horizon, s>>>(p, d_out);
    cudaEventRecord(e1, s);
    cudaEventSynchronize(e1);
    float ms = 0.0f;
    cudaEventElapsedTime(&ms, e0, e1);
    if (i >= 200) t.push_back(ms * 1e3);
  }
  f.chain_us = median(t);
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
