#include "server/service/backend_registry.hpp"

#include <algorithm>
#include <utility>

#include "server/mppi/cpu_rollout_backend.hpp"
#include "server/mppi/cuda_rollout_backend.hpp"

namespace mppi::service {

BackendRegistry::BackendRegistry(ThreadPool& rollout_pool, std::string preferred,
                                 GpuBatcher::BatchObserver gpu_observer, const CudaTuning& cuda_tuning)
    : pool_(rollout_pool), preferred_(std::move(preferred)) {
  if (preferred_ == "cpu") return;
  const CudaDeviceInfo info = probeCudaDevice();
  device_ = info.description;
  if (info.available)
    batcher_ = std::make_unique<GpuBatcher>(std::make_unique<CudaBatchRunner>(cuda_tuning), std::move(gpu_observer));
}

std::vector<std::string> BackendRegistry::available() const {
  if (batcher_) return {"cuda", "cpu"};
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
                                                        bool bulk) const {
  if (resolved_name == "cpu")
    return std::make_unique<CpuRolloutBackend>(bulk && bulk_pool_ ? *bulk_pool_ : pool_, &cancel_);
  if (resolved_name == "cuda" && batcher_) {
    return std::make_unique<CudaRolloutBackend>(*batcher_, shape);
  }
  return nullptr;
}

}  // namespace mppi::service
