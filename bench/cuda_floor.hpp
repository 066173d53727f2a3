#pragma once
// What one GPU iteration cannot beat, measured on the device: the launch-and-wait round trip of
// a kernel that only publishes a flag, the same with a region read from mapped host memory, the
// small copies in and out, and the sequential chain of one rollout (one warp running the real
// rollout code, so nothing is hidden by parallelism), also without its noise and costs.
#include "core/drone_model.hpp"

namespace mppi::bench {

struct CudaFloor {
  double launch_sync_us = 0.0;   ///< empty kernel launch + cudaStreamSynchronize, median
  double launch_flag_us = 0.0;   ///< launch of a kernel writing a mapped flag + host spin on it
  double mapped_read_us = 0.0;   ///< the same, 16 blocks first reading `bytes` of mapped host memory
  double copies_us = 0.0;        ///< H2D + D2H of `bytes` each way with a sync, median
  double chain_us = 0.0;         ///< one warp of rollouts of `horizon` steps (in-kernel time), median
  double noise_chain_us = 0.0;     ///< drawing the N inputs alone
  double dynamics_chain_us = 0.0;  ///< the chain of core::step alone: no noise, no costs
  double sm_ghz = 0.0;             ///< SM clock during the chain (clock64 cycles / globaltimer ns)
};

/// Returns zeros when no device is present.
CudaFloor measureCudaFloor(const core::DroneModel& model, int horizon, int bytes);

}  // namespace mppi::bench
