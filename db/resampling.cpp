#include "db/resampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/dynamics.hpp"
#include "core/state_interpolation.hpp"

namespace mppi::db {

float Primitive::pathLength() const {
  float len = 0.0f;
  for (size_t i = 1; i < states.size(); ++i) len += core::norm(states[i].position - states[i - 1].position);
  return len;
}

void resample(const std::vector<double>& times, Primitive* p, float step) {
  const size_t n = p->states.size();
  if (times.size() != n || n < 2) throw std::invalid_argument("resample: need at least two samples with times");
  if (!(step > 0.0f)) throw std::invalid_argument("resample: time step must be > 0");
  for (size_t i = 1; i < n; ++i)
    if (!(times[i] > times[i - 1])) throw std::invalid_argument("resample: times must increase strictly");
  const double t0 = times.front(), t1 = times.back();
  const size_t m = static_cast<size_t>(std::floor((t1 - t0) / step + 1e-6)) + 1;
  std::vector<core::State> states(m);
  std::vector<RotorThrusts> rotors(p->rotor_thrusts.empty() ? 0 : m);
  std::vector<core::Control> controls(p->controls.empty() ? 0 : m);
  size_t seg = 0;
  for (size_t k = 0; k < m; ++k) {
    const double t = t0 + static_cast<double>(k) * step;
    while (seg + 2 < n && times[seg + 1] <= t) ++seg;
    const float f = static_cast<float>(std::clamp((t - times[seg]) / (times[seg + 1] - times[seg]), 0.0, 1.0));
    states[k] = core::interpolateState(p->states[seg], p->states[seg + 1], f);
    const size_t hold = f >= 1.0f ? seg + 1 : seg;
    if (!rotors.empty()) rotors[k] = p->rotor_thrusts[hold];
    if (!controls.empty()) controls[k] = p->controls[hold];
  }
  p->states.swap(states);
  p->rotor_thrusts.swap(rotors);
  p->controls.swap(controls);
  p->time_step_s = step;
}

void moveToOrigin(Primitive* p) {
  if (p->states.empty()) return;
  const core::Vec3 o = p->states.front().position;
  for (auto& s : p->states) s.position = s.position - o;
  for (auto& w : p->waypoints) w = w - o;
}

void completeInputs(const core::DroneModel& model, Primitive* p) {
  const size_t n = p->states.size();
  if (p->controls.empty() && p->rotor_thrusts.empty())
    throw std::invalid_argument("primitive needs rotor_thrusts or controls");
  if (p->controls.empty()) {
    p->controls.resize(n);
    for (size_t i = 0; i < n; ++i) {
      float f = 0.0f;
      for (float t : p->rotor_thrusts[i]) f += t;
      // The desired rate is the rate the next sample reaches: the rate input path (Eq. 2.14)
      // tracks a desired rate within one step.
      const core::Vec3 w = p->states[std::min(i + 1, n - 1)].body_rate;
      p->controls[i] = {f, w};
    }
  }
  if (p->rotor_thrusts.empty()) {
    p->rotor_thrusts.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const core::FeasibleInput in = core::feasibleInput(model, p->states[i], p->controls[i], p->time_step_s);
      for (int r = 0; r < core::kRotorCount; ++r) p->rotor_thrusts[i][r] = in.rotor[r];
    }
  }
}

}  // namespace mppi::db
