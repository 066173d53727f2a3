#pragma once
// What one GPU iteration cannot beat, measured on the device: the launch-and-sync round trip
// of an empty kernel, the small copies in and out, and the sequential RK4 chain of one rollout
// (one warp running the real rollout code, so nothing is hidden by parallelism).
#include "core/drone_model.hpp"

namespace mppi::bench {

struct CudaFloor {
  double launch_sync_us = 0.0;  ///< empty kernel launch + stream sync, median
  double copies_us = 0.0;       ///< H2D + D2H of `bytes` each way with a sync, median
  double chain_us = 0.0;        ///< one warp of rollouts of `horizon` steps (event time), median
};

/// Returns zeros when no device is present.
CudaFloor measureCudaFloor(const core::DroneModel& model, int horizon, int bytes);

}  // namespace mppi::bench
