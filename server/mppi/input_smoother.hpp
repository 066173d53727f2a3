#pragma once
// Savitzky-Golay smoothing of the nominal inputs after each update (quadratic, window 2m + 1),
// over the horizon and the inputs already applied before it. MPPI's update with a small lambda
// (Table 5.7: 1e-3) is nearly the single best sample, whose noise is white from step to step, so
// the commanded body rates jump by up to the rate limit between control periods (seen on the
// x500: +-3 rad/s step to step). On a drone whose mixer gives torque priority over thrust, as the
// realistic plant's does, those jumps also lift the thrust the drone really gets. Smoothing is
// one of the usual cures (it keeps a quadratic's shape, so slow manoeuvres pass unchanged); off
// (m = 0) it is the thesis's Alg. 2.
#include <deque>
#include <vector>

#include "core/state.hpp"

namespace mppi {

class InputSmoother {
 public:
  /// `half_width` m (0: off); the nominal's step and the control period, to find the applied
  /// inputs at the nominal's spacing before it.
  InputSmoother(int half_width, float step_s, float control_period_s);

  /// Smooths `nominal` (horizon entries, the first applied next) in place; false when off (the
  /// nominal is left as it is).
  bool smooth(std::vector<core::Control>& nominal);
  /// The input applied this control period (the history the next smoothing looks back on).
  void applied(const core::Control& u);

  /// The quadratic Savitzky-Golay weight of offset i in a window of half width m (sum 1).
  static float weight(int m, int i);

 private:
  int m_;
  int periods_per_step_;            ///< control periods per nominal step (at least 1)
  std::deque<core::Control> past_;  ///< applied inputs, newest first
  std::vector<core::Control> scratch_;
};

}  // namespace mppi
