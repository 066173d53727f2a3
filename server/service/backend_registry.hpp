#pragma once
// Which rollout backends this server can offer, and a factory for a session's backend.
#include <memory>
#include <string>
#include <vector>

#include "mppi/rollout_backend.hpp"
#include "mppi/thread_pool.hpp"

namespace mppi::service {

class BackendRegistry {
 public:
  /// `preferred` is "auto" or a backend name; validated by the caller (see resolve()).
  BackendRegistry(ThreadPool& rollout_pool, std::string preferred);

  std::vector<std::string> available() const;
  std::string defaultBackend() const;
  std::string deviceDescription() const { return {}; }
  /// Resolves "auto"/"" to the default; returns empty when the name is not available here.
  std::string resolve(const std::string& requested) const;
  std::unique_ptr<RolloutBackend> create(const std::string& resolved_name) const;
  int cpuThreads() const { return pool_.threads(); }

 private:
  ThreadPool& pool_;
  std::string preferred_;
};

}  // namespace mppi::service
