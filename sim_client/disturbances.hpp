#pragma once
// What stands between the drone and the controller besides the plant's physics, each seeded per
// run and each off by default: wind (constant plus gusts), noise on the state estimate the server
// receives, and latency (fixed plus jitter) before a command reaches the drone.
#include <cstdint>
#include <deque>
#include <random>

#include "core/state.hpp"

namespace mppi::sim {

/// Air velocity: a constant wind plus gusts, each axis an Ornstein-Uhlenbeck process with the
/// stated standard deviation and correlation time (a common stand-in for turbulence models).
class WindField {
 public:
  WindField(core::Vec3 mean_m_s, float gust_std_m_s, float gust_time_s, std::uint64_t seed);
  /// The air velocity at time t; times must not go backwards.
  core::Vec3 at(double t);

 private:
  core::Vec3 mean_, gust_;
  float std_, tau_;
  double t_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<float> normal_{0.0f, 1.0f};
};

/// Gaussian noise on position, velocity, attitude (a small random rotation) and body rate.
struct EstimationNoiseStd {
  float position_m = 0.0035f;   // the reference figures (RotorPy, per sample at 100 Hz):
  float velocity_m_s = 0.035f;  // ../shared/reference/mrs-x500-model.md
  float attitude_rad = 0.0035f;
  float body_rate_rad_s = 0.0035f;
};

class EstimationNoise {
 public:
  /// `scale` multiplies the reference figures; 0 passes states through unchanged.
  EstimationNoise(float scale, std::uint64_t seed, EstimationNoiseStd std = {});
  core::State apply(const core::State& truth);

 private:
  core::Vec3 draw(float sigma);
  float scale_;
  EstimationNoiseStd std_;
  std::mt19937_64 rng_;
  std::normal_distribution<float> normal_{0.0f, 1.0f};
};

/// Commands on their way to the drone: each arrives `latency + U(0, jitter)` after it was sent;
/// the drone flies the newest one sent of those that have arrived (a late older one is dropped).
class CommandDelay {
 public:
  CommandDelay(float latency_s, float jitter_s, std::uint64_t seed);
  /// A command sent at `sent_s`; `immediate` ones (the drone's own failsafe) arrive at once.
  void send(double sent_s, const core::Control& command, bool immediate = false);
  /// The next arrival after `t` that changes the command flown, or +infinity.
  double nextChange(double t) const;
  /// Makes everything that has arrived by `t` current; returns the command flown from `t` on.
  const core::Control& flownAt(double t);
  bool anyArrived() const { return arrived_; }
  /// How long the newest command that came over the link took from its state to taking effect
  /// (what a drone reports as DroneState.command_latency_s); negative before the first.
  double lastLinkLatency() const { return last_link_latency_; }

 private:
  struct InFlight {
    double arrival_s;
    double sent_s;
    bool over_link;
    std::uint64_t order;
    core::Control command;
  };
  float latency_, jitter_;
  std::mt19937_64 rng_;
  std::deque<InFlight> in_flight_;
  std::uint64_t sent_ = 0, current_order_ = 0;
  core::Control current_;
  bool arrived_ = false;
  double last_link_latency_ = -1.0;
};

}  // namespace mppi::sim
