#include "server/service/backend_registry.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "server/mppi/cpu_rollout_backend.hpp"
#include "server/mppi/cuda_rollout_backend.hpp"

namespace mppi::service {

BackendRegistry::BackendRegistry(ThreadPool& rollout_pool, std::string preferred, GpuObserver gpu_observer,
                                 const CudaTuning& cuda_tuning, std::vector<int> gpus, RunnerFactory factory)
    : pool_(rollout_pool), preferred_(std::move(preferred)) {
  if (preferred_ == "cpu") return;
  if (!factory) {
    const CudaDeviceInfo first = probeCudaDevice();
    device_ = first.description;
    if (!first.available) return;
    const int visible = cudaDeviceCount();
    if (gpus.empty())
      for (int i = 0; i < visible; ++i) gpus.push_back(i);
    for (const int ordinal : gpus)
      if (ordinal < 0 || ordinal >= visible)
        throw std::invalid_argument("--gpus: there is no CUDA device " + std::to_string(ordinal) +
                                    " (this process sees " + std::to_string(visible) + ")");
    factory = [cuda_tuning](int ordinal) {
      CudaTuning t = cuda_tuning;
      t.device = ordinal;
      return std::unique_ptr<BatchRunner>(std::make_unique<CudaBatchRunner>(t));
    };
  }
  std::string joined;
  for (size_t i = 0; i < gpus.size(); ++i) {
    const int index = static_cast<int>(i);
    GpuBatcher::BatchObserver observer;
    if (gpu_observer) observer = [gpu_observer, index](const BatchTiming& t) { gpu_observer(index, t); };
    batchers_.push_back(std::make_unique<GpuBatcher>(factory(gpus[i]), std::move(observer)));
    const std::string name = batchers_.back()->device().description;
    devices_.push_back("cuda:" + std::to_string(gpus[i]) + " " + name);
    joined += (i ? "; [" : "[") + std::to_string(i) + "] " + devices_.back();
  }
  if (!batchers_.empty()) device_ = batchers_.size() == 1 ? batchers_[0]->device().description : joined;
}

std::vector<std::string> BackendRegistry::available() const {
  if (!batchers_.empty()) return {"cuda", "cpu"};
  return {"cpu"};
}

std::string BackendRegistry::defaultBackend() const {
  if (preferred_ == "auto" || preferred_.empty()) return available().front();
  return preferred_;
}

std::string BackendRegistry::resolve(const std::string& requested) const {
  const std::string name = requested.empty() || requested == "auto" ? defaultBackend() : requested;
  const auto names = available();
  return std::find(names.begin(), names.end(), name) != names.end() ? name : std::string{};
}

std::unique_ptr<RolloutBackend> BackendRegistry::create(const std::string& resolved_name, const SessionShape& shape,
                                                        bool bulk, int* gpu) const {
  if (gpu != nullptr) *gpu = -1;
  if (resolved_name == "cpu")
    return std::make_unique<CpuRolloutBackend>(bulk && bulk_pool_ ? *bulk_pool_ : pool_, &cancel_);
  if (resolved_name != "cuda" || batchers_.empty()) return nullptr;
  // The least loaded GPU, the lowest index on a tie; the reservation (in the backend's
  // constructor) is made under the same lock, so that sessions starting together spread.
  std::lock_guard<std::mutex> lock(placing_);
  size_t best = 0;
  for (size_t i = 1; i < batchers_.size(); ++i)
    if (batchers_[i]->activeWork() < batchers_[best]->activeWork()) best = i;
  if (gpu != nullptr) *gpu = static_cast<int>(best);
  return std::make_unique<CudaRolloutBackend>(*batchers_[best], shape);
}

}  // namespace mppi::service
