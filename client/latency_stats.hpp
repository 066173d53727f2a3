#pragma once
// Percentiles of latency samples, shared by the clients and the benchmarks.
#include <algorithm>
#include <vector>

namespace mppi::client {

/// Linear-interpolated percentile p in [0, 100]; 0 for no samples.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

}  // namespace mppi::client
