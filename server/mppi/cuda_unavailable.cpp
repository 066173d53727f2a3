// The CUDA runner in a build without nvcc: no device, and constructing one says so.
#include <stdexcept>

#include "server/mppi/cuda_batch_runner.hpp"

namespace mppi {

struct CudaBatchRunner::Impl {};

CudaDeviceInfo probeCudaDevice(int) {
  CudaDeviceInfo info;
  info.description = "this build has no CUDA backend (nvcc was not found at configure time)";
  return info;
}

int cudaDeviceCount() { return 0; }

CudaBatchRunner::CudaBatchRunner(const CudaTuning&) { throw std::runtime_error(probeCudaDevice().description); }
CudaBatchRunner::~CudaBatchRunner() = default;
void CudaBatchRunner::reserve(const BatchCapacity&) {}
void CudaBatchRunner::run(BatchItem*, int) { throw std::runtime_error(probeCudaDevice().description); }
BatchTiming CudaBatchRunner::lastTiming() const { return {}; }
const CudaDeviceInfo& CudaBatchRunner::device() const {
  static const CudaDeviceInfo none = probeCudaDevice();
  return none;
}

}  // namespace mppi
