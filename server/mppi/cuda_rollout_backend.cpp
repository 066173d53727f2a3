#include "server/mppi/cuda_rollout_backend.hpp"

namespace mppi {

IterationStats CudaRolloutBackend::improve(const core::RolloutProblem& problem, core::Control* updated_nominal) {
  IterationStats stats;
  BatchItem item;
  item.problem = &problem;
  item.updated_nominal = updated_nominal;
  item.stats = &stats;
  batcher_.submit(item);
  return stats;
}

}  // namespace mppi
