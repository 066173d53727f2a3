#include "sim_client/flight_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mppi::sim {

void RunningStats::add(double v) {
  sum_ += v;
  sq_sum_ += v * v;
  max_ = std::max(max_, v);
  ++n_;
}

double RunningStats::stddev() const {
  if (n_ == 0) return 0.0;
  const double m = mean();
  return std::sqrt(std::max(0.0, sq_sum_ / static_cast<double>(n_) - m * m));
}

void FlightRecorder::addSample(core::Vec3 position, core::Vec3 velocity, double /*dt*/) {
  if (has_last_) distance_ += core::norm(position - last_);
  last_ = position;
  has_last_ = true;
  speed_.add(core::norm(velocity));
}

void FlightRecorder::finish(FlightResult* out) const {
  out->distance_m = distance_;
  out->speed_mean_m_s = speed_.mean();
  out->speed_std_m_s = speed_.stddev();
  out->speed_max_m_s = speed_.max();
  out->reference_distance_mean_m = reference_distance_.mean();
  out->reference_distance_std_m = reference_distance_.stddev();
  out->reference_distance_max_m = reference_distance_.max();
}

MeanStd meanStd(const std::vector<double>& v) {
  MeanStd r;
  if (v.empty()) return r;
  for (double x : v) r.mean += x;
  r.mean /= static_cast<double>(v.size());
  for (double x : v) r.std += (x - r.mean) * (x - r.mean);
  r.std = v.size() > 1 ? std::sqrt(r.std / static_cast<double>(v.size() - 1)) : 0.0;
  return r;
}

std::string summaryHeader() {
  return "| track | runs | successful [%] | waypoints passed | distance [m] | time [s] | speed [m/s] | max speed [m/s] "
         "| "
         "collisions |\n"
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
}

std::string summaryRow(const std::string& track, const std::vector<FlightResult>& runs) {
  std::vector<double> dist, time, speed, passed;
  double max_speed = 0.0;
  int success = 0, total = 0, collisions = 0;
  for (const auto& r : runs) {
    collisions += r.collisions;
    dist.push_back(r.distance_m);
    time.push_back(r.time_s);
    speed.push_back(r.speed_mean_m_s);
    passed.push_back(r.waypoints_passed);
    max_speed = std::max(max_speed, r.speed_max_m_s);
    success += r.success ? 1 : 0;
    total = r.waypoints_total;
  }
  // The speed column pools the per-flight means and stds, as the thesis reports one avg +- std.
  double pooled_var = 0.0;
  for (const auto& r : runs) pooled_var += r.speed_std_m_s * r.speed_std_m_s;
  pooled_var = runs.empty() ? 0.0 : pooled_var / static_cast<double>(runs.size());
  const MeanStd d = meanStd(dist), t = meanStd(time), s = meanStd(speed), p = meanStd(passed);
  char buf[512];
  std::snprintf(
      buf, sizeof buf, "| %s | %zu | %.0f | %.2f / %d | %.2f ± %.2f | %.2f ± %.2f | %.2f ± %.2f | %.2f | %d |\n",
      track.c_str(), runs.size(), runs.empty() ? 0.0 : 100.0 * success / static_cast<double>(runs.size()), p.mean,
      total, d.mean, d.std, t.mean, t.std, s.mean, std::sqrt(pooled_var + s.std * s.std), max_speed, collisions);
  return buf;
}

std::string latencyLine(const std::vector<FlightResult>& runs) {
  std::vector<double> rtt, beyond, solve, query;
  for (const auto& r : runs) {
    query.insert(query.end(), r.query_step_solve_s.begin(), r.query_step_solve_s.end());
    rtt.insert(rtt.end(), r.round_trip_s.begin(), r.round_trip_s.end());
    beyond.insert(beyond.end(), r.beyond_solve_s.begin(), r.beyond_solve_s.end());
    solve.insert(solve.end(), r.solve_s.begin(), r.solve_s.end());
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "latency over %zu steps: round trip p50 %.0f us p99 %.0f us | solve p50 %.0f us p99 %.0f us | "
                "beyond solve p50 %.0f us p99 %.0f us",
                rtt.size(), 1e6 * percentile(rtt, 50), 1e6 * percentile(rtt, 99), 1e6 * percentile(solve, 50),
                1e6 * percentile(solve, 99), 1e6 * percentile(beyond, 50), 1e6 * percentile(beyond, 99));
  std::string line = buf;
  if (!query.empty()) {
    std::snprintf(buf, sizeof buf, " | steps that queried the database (%zu): solve p50 %.0f us p99 %.0f us",
                  query.size(), 1e6 * percentile(query, 50), 1e6 * percentile(query, 99));
    line += buf;
  }
  return line;
}

}  // namespace mppi::sim
