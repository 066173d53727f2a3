#pragma once
// Per-flight and per-experiment statistics: the columns of thesis Table 5.3 plus latency.
#include <cstdint>
#include <string>
#include <vector>

#include "client/latency_stats.hpp"
#include "core/vec_math.hpp"

namespace mppi::sim {

/// One step of a flight as the plots draw it.
struct PathSample {
  double t_s = 0.0;
  core::Vec3 position;
  std::int64_t primitive_id = 0;  ///< the primitive the step's command tracked, 0 for none
};

struct FlightResult {
  std::string track;
  std::uint64_t seed = 0;
  int waypoints_total = 0;
  int waypoints_passed = 0;
  bool success = false;  ///< every waypoint passed, in order, without a crash or collision
  std::string crash;     ///< "" or why the flight ended early: ground, tilt, box, non-finite
  int collisions = 0;    ///< times the drone entered an obstacle (its centre, no clearance)
  double distance_m = 0.0;
  double time_s = 0.0;  ///< until the last waypoint (or the end of the flight)
  double speed_mean_m_s = 0.0;
  double speed_std_m_s = 0.0;
  double speed_max_m_s = 0.0;
  /// Distance from the drone to the reference at each command's state (d_ref of Table 5.8).
  double reference_distance_mean_m = 0.0;
  double reference_distance_std_m = 0.0;
  double reference_distance_max_m = 0.0;
  int failsafe_steps = 0;              ///< steps flown on the failsafe (stale commands)
  int failovers = 0;                   ///< sessions resumed on another server
  double longest_resume_s = 0.0;       ///< the longest of those resumes, broken stream to accepted
  int primitive_steps = 0;             ///< commands whose plan tracked a motion primitive
  int fallback_steps = 0;              ///< commands on the primitive reference's linear fallback
  std::string server_note;             ///< SessionAccepted.note: why the session flies as it does
  std::vector<double> round_trip_s;    ///< send -> command received, per step
  std::vector<double> beyond_solve_s;  ///< round trip minus the server's solve time
  std::vector<double> solve_s;
  /// Solve times of the steps whose command tracked a primitive other than the step before's:
  /// the steps in which the server queried the database.
  std::vector<double> query_step_solve_s;
  std::vector<PathSample> path;  ///< every step, when FlightOptions::record_path is set
};

/// Accumulates one flight sample by sample.
/// Mean, population standard deviation and maximum of a stream of values, kept as sums.
class RunningStats {
 public:
  void add(double v);
  double mean() const { return n_ > 0 ? sum_ / static_cast<double>(n_) : 0.0; }
  double stddev() const;
  double max() const { return max_; }

 private:
  double sum_ = 0.0, sq_sum_ = 0.0, max_ = 0.0;
  long n_ = 0;
};

class FlightRecorder {
 public:
  void addSample(core::Vec3 position, core::Vec3 velocity, double dt);
  /// The drone's distance to the reference at a command's state (d_ref).
  void addReferenceDistance(double d) { reference_distance_.add(d); }
  void finish(FlightResult* out) const;

 private:
  bool has_last_ = false;
  core::Vec3 last_;
  double distance_ = 0.0;
  RunningStats speed_, reference_distance_;
};

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;
};
MeanStd meanStd(const std::vector<double>& v);
using client::percentile;

/// Prints the Table 5.3 columns for a set of runs on one track ("mean ± std").
std::string summaryRow(const std::string& track, const std::vector<FlightResult>& runs);
std::string summaryHeader();
std::string latencyLine(const std::vector<FlightResult>& runs);

}  // namespace mppi::sim
