#pragma once
// The MPPI loop of Alg. 2, one iteration per control step: sample and score rollouts around the
// nominal sequence (through the backend), update it (Eq. 2.9), emit its first control, shift.
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "core/mppi_settings.hpp"
#include "server/mppi/input_smoother.hpp"
#include "server/mppi/rollout_backend.hpp"

namespace mppi {

/// Thrown by iterate() when the plan stays non-finite even when solved again from hover.
struct NonFinitePlan : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class MppiOptimizer {
 public:
  MppiOptimizer(const core::DroneModel& model, const core::MppiSettings& settings, RolloutBackend& backend);

  struct Output {
    core::Control command;
    IterationStats stats;
  };

  /// One iteration from the measured state. `reference` holds horizon states (t + dt .. t + N dt),
  /// tracked with the c^ref weights; `waypoints` are the remaining ones, next first.
  Output iterate(const core::State& measured, const core::State* reference, const std::vector<core::Vec3>& waypoints,
                 int first_waypoint, const std::vector<core::Obstacle>& obstacles);
  /// The same with the reference term's weights (c^pi along a primitive) and the Eq. 4.9 target.
  Output iterate(const core::State& measured, const core::State* reference,
                 const core::TrackingWeights& reference_weights, const core::StartStateTarget& start_target,
                 const std::vector<core::Vec3>& waypoints, int first_waypoint,
                 const std::vector<core::Obstacle>& obstacles);

  /// The entries at the end of the nominal that the last shift filled by repeating the last
  /// input (Alg. 2 line 17); the caller may overwrite them (e.g. with a primitive's inputs).
  int repeatedTail() const { return repeated_tail_; }
  void overwriteNominal(int j, const core::Control& u) {
    nominal_[static_cast<size_t>(j)] = core::clampToLimits(model_, u);
  }

  const std::vector<core::Control>& nominal() const { return nominal_; }
  std::uint64_t iterations() const { return iteration_; }
  const core::MppiSettings& settings() const { return settings_; }
  /// The linear reference's pace (a session update); nothing else of the settings changes in flight.
  void setReferenceSpeed(float speed_m_s) { settings_.reference_speed_m_s = speed_m_s; }
  /// Iterations whose plan came back non-finite and were solved again from hover.
  std::uint64_t recoveries() const { return recoveries_; }
  const core::DroneModel& model() const { return model_; }

 private:
  void shiftNominal(float steps);
  bool finitePlan() const;

  core::DroneModel model_;
  core::MppiSettings settings_;
  RolloutBackend& backend_;
  core::Control noise_std_;
  std::vector<core::Control> nominal_;  ///< u_nom, N entries
  std::vector<core::Control> shifted_;  ///< scratch for fractional shifts
  core::Control previous_;              ///< last emitted command
  InputSmoother smoother_;
  std::uint64_t iteration_ = 0;
  std::uint64_t recoveries_ = 0;
  int repeated_tail_ = 0;
};

}  // namespace mppi
