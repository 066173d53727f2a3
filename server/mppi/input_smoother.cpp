#include "server/mppi/input_smoother.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {

float InputSmoother::weight(int m, int i) {
  const float mm = static_cast<float>(m);
  const float num = 3.0f * (3.0f * mm * mm + 3.0f * mm - 1.0f) - 15.0f * static_cast<float>(i * i);
  return num / ((2.0f * mm - 1.0f) * (2.0f * mm + 1.0f) * (2.0f * mm + 3.0f));
}

InputSmoother::InputSmoother(int half_width, float step_s, float control_period_s)
    : m_(std::max(0, half_width)),
      periods_per_step_(std::max(1, static_cast<int>(std::lround(step_s / control_period_s)))) {}

void InputSmoother::applied(const core::Control& u) {
  if (m_ < 2) return;  // a quadratic through 3 points is the points themselves
  past_.push_front(u);
  const size_t keep = static_cast<size_t>(m_) * static_cast<size_t>(periods_per_step_);
  while (past_.size() > keep) past_.pop_back();
}

bool InputSmoother::smooth(std::vector<core::Control>& nominal) {
  const int n = static_cast<int>(nominal.size());
  if (m_ < 2 || n == 0) return false;
  // Entry j of the extended sequence: the nominal for j >= 0 (its last entry repeated past the
  // end), the input applied -j steps ago for j < 0 (the oldest known, or the nominal's first,
  // where there is no such history yet).
  auto at = [&](int j) -> const core::Control& {
    if (j >= 0) return nominal[static_cast<size_t>(std::min(j, n - 1))];
    if (past_.empty()) return nominal.front();
    const size_t back = static_cast<size_t>(-j * periods_per_step_ - 1);
    return past_[std::min(back, past_.size() - 1)];
  };
  scratch_.assign(nominal.size(), core::Control{0.0f, {}});
  for (int j = 0; j < n; ++j)
    for (int i = -m_; i <= m_; ++i) scratch_[static_cast<size_t>(j)] = scratch_[j] + weight(m_, i) * at(j + i);
  nominal.swap(scratch_);
  return true;
}

}  // namespace mppi
