#include "server/mppi/delay_compensator.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {
namespace {

constexpr double kWeight = 0.1;  // of a new report in the running mean: about the last 10 steps

void blend(double value, double* mean, bool* has) {
  *mean = *has ? (1.0 - kWeight) * *mean + kWeight * value : value;
  *has = true;
}

}  // namespace

void DelayCompensator::reportLatency(double latency_s) {
  if (std::isfinite(latency_s) && latency_s >= 0.0) blend(std::min(latency_s, kMaxLatencyS), &reported_, &has_report_);
}

void DelayCompensator::reportSolveTime(double solve_s) {
  if (std::isfinite(solve_s) && solve_s >= 0.0) blend(std::min(solve_s, kMaxLatencyS), &solve_, &has_solve_);
}

void DelayCompensator::commandSent(double stamp_s, const core::Control& command) {
  if (!sent_.empty() && stamp_s <= sent_.back().stamp_s) sent_.clear();  // stamps went back: a new clock
  sent_.push_back({stamp_s, command});
  // Keep what can still take effect within the largest latency, plus the one flying before it.
  while (sent_.size() > 2 && sent_[1].stamp_s < stamp_s - kMaxLatencyS) sent_.pop_front();
}

double DelayCompensator::expectedLatency() const {
  if (has_report_) return reported_;
  return has_solve_ ? solve_ : 0.0;
}

core::State DelayCompensator::predict(const core::DroneModel& model, const core::State& measured, double stamp_s,
                                      float max_step_s, float rate_response_s) const {
  const double latency = expectedLatency();
  if (latency <= 0.0 || sent_.empty()) return measured;
  core::State x = measured;
  const double end = stamp_s + latency;
  double t = stamp_s;
  // The command flying at t: the last one sent for a state stamped at or before t - latency
  // (before any, the oldest known).
  size_t flying = 0;
  while (flying + 1 < sent_.size() && sent_[flying + 1].stamp_s + latency <= t) ++flying;
  while (t < end - 1e-9) {
    const double change = flying + 1 < sent_.size() ? sent_[flying + 1].stamp_s + latency : end;
    const double until = std::min({end, change, t + static_cast<double>(max_step_s)});
    if (until > t) {
      const float h = static_cast<float>(until - t);
      x = core::step(model, x, sent_[flying].command, h, std::max(rate_response_s, h));
    }
    t = until;
    if (flying + 1 < sent_.size() && sent_[flying + 1].stamp_s + latency <= t + 1e-12) ++flying;
  }
  return x;
}

}  // namespace mppi
