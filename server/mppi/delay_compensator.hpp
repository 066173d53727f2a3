#pragma once
// Delay compensation by prediction (thesis 5.4, which proposes it and leaves it for later): a
// command reaches the drone some latency after the state it answers was measured, so the
// optimisation starts from the state the drone will be in by then - the measured one flown
// forward, through the controller's model, under the commands already sent that will still be
// flying during that latency. The latency is the session's own, measured: the clients report
// for each state how long their last command took from its state's stamp to taking effect
// (DroneState.command_latency_s); without reports it is the server's own solve time.
#include <deque>

#include "core/dynamics.hpp"

namespace mppi {

class DelayCompensator {
 public:
  /// The largest latency compensated [s]; reports beyond it are taken as this.
  static constexpr double kMaxLatencyS = 0.5;

  /// A client's report: its last command took effect `latency_s` after its state's stamp.
  void reportLatency(double latency_s);
  /// The server's own time from a state to its command, used while no client reports.
  void reportSolveTime(double solve_s);
  /// The command that answers the state stamped `stamp_s` (it takes effect at stamp + latency).
  void commandSent(double stamp_s, const core::Control& command);

  /// The latency predicted over [s]: the mean of the recent reports (exponentially weighted).
  double expectedLatency() const;
  /// `measured` (stamped `stamp_s`) flown forward over expectedLatency(): the commands sent for
  /// earlier states take effect at their stamps plus the latency, in steps of at most `max_step_s`.
  /// A body-rate command is reached as the rollouts assume (Eq. 2.14 over `rate_response_s`, the
  /// prediction step; never faster than the step integrated): the prediction is the controller's
  /// own model of its commands. Eq. 2.14 over each short step instead snaps the rates within
  /// milliseconds, which no rate loop does; on the realistic x500 (rate t63 0.05 s) that made the
  /// laps with prediction slower than without (docs/realistic-plant.md, "Delay compensation").
  core::State predict(const core::DroneModel& model, const core::State& measured, double stamp_s, float max_step_s,
                      float rate_response_s) const;

 private:
  struct Sent {
    double stamp_s;
    core::Control command;
  };
  std::deque<Sent> sent_;  ///< by stamp, the last kMaxLatencyS and one more
  double reported_ = 0.0, solve_ = 0.0;
  bool has_report_ = false, has_solve_ = false;
};

}  // namespace mppi
