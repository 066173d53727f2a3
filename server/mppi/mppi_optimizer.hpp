#pragma once
// The MPPI loop of Alg. 2, one iteration per control step: sample and score rollouts around the
// nominal sequence (through the backend), update it (Eq. 2.9), emit its first control, shift.
#include <cstdint>
#include <vector>

#include "server/mppi/mppi_settings.hpp"
#include "server/mppi/rollout_backend.hpp"

namespace mppi {

class MppiOptimizer {
 public:
  MppiOptimizer(const core::DroneModel& model, const MppiSettings& settings, RolloutBackend& backend);

  struct Output {
    core::Control command;
    IterationStats stats;
  };

  /// One iteration from the measured state. `reference` holds horizon states (t + dt .. t + N dt);
  /// `waypoints` are the remaining ones, next first.
  Output iterate(const core::State& measured, const core::State* reference,
                 const std::vector<core::Vec3>& waypoints, int first_waypoint,
                 const std::vector<core::Cylinder>& obstacles);

  const std::vector<core::Control>& nominal() const { return nominal_; }
  std::uint64_t iterations() const { return iteration_; }
  const MppiSettings& settings() const { return settings_; }
  const core::DroneModel& model() const { return model_; }

 private:
  void shiftNominal(float steps);

  core::DroneModel model_;
  MppiSettings settings_;
  RolloutBackend& backend_;
  core::Control noise_std_;
  std::vector<core::Control> nominal_;  ///< u_nom, N entries
  std::vector<core::Control> shifted_;  ///< scratch for fractional shifts
  core::Control previous_;              ///< last emitted command
  std::uint64_t iteration_ = 0;
};

}  // namespace mppi
