#pragma once
// The thesis's flight experiments as one run (Tables 5.3-5.5, Figures 5.5, 5.6, 5.8, 5.9): tracks
// x variants x runs, flown as parallel sessions against one server, reported as the Table 5.3
// columns plus the lap time against the track's time-optimal flight (db/trajopt).
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/mppi_settings.hpp"
#include "core/track.hpp"
#include "sim_client/flight_runner.hpp"

namespace mppi::sim {

/// One controller configuration under test: settings changed from the common base.
struct Variant {
  std::string name;
  std::string description;  ///< what the thesis calls it, for the report
  std::function<void(core::MppiSettings&)> apply;
  std::vector<std::string> settings;  ///< the names of the settings `apply` changes (sent to the server)
};

/// linear (today's reference), primitive (Table 5.3: full state), primitive-position (Table 5.4:
/// c_q^pi = c_v^pi = c_omega^pi = 0), primitive-repeat-last (Table 5.5: no database inputs).
std::vector<Variant> standardVariants();
/// The variants named (comma-separated names of standardVariants()); throws on an unknown one.
std::vector<Variant> selectVariants(const std::string& names);

struct ExperimentPlan {
  std::vector<core::Track> tracks;
  std::vector<Variant> variants;
  int runs = 10;  ///< per track and variant, noise seeds first_seed, first_seed + 1, ...
  std::uint64_t first_seed = 1;
  int parallel = 2;    ///< sessions in flight at once
  FlightOptions base;  ///< settings and overrides shared by every variant
};

struct RunRecord {
  int track = 0;    ///< index into the plan's tracks
  int variant = 0;  ///< index into the plan's variants
  int run = 0;
  bool ran = false;  ///< false: the session could not run (error says why)
  std::string error;
  FlightResult result;
};

/// Flies every (track, variant, run) of the plan, `parallel` sessions at a time, calling
/// `progress(done, total)` after each. Records come back in plan order.
std::vector<RunRecord> runExperiment(const std::shared_ptr<grpc::Channel>& channel, const ExperimentPlan& plan,
                                     const std::function<void(int, int)>& progress);

/// The time-optimal flight time of each track, around its obstacles (nullopt where there is none
/// to compare with: no convergence).
struct TimeOptimal {
  std::optional<double> time_s;
  std::string note;  ///< why there is none, or how it was solved
};

/// Markdown: per track, a row per variant with the Table 5.3 columns, the time-optimal time and
/// the lap ratio; then per variant the mean ratio and the lap time against the first variant.
std::string experimentMarkdown(const ExperimentPlan& plan, const std::vector<RunRecord>& records,
                               const std::vector<TimeOptimal>& optimal);
/// CSV: one row per run (track, variant, run, seed, success, crash, collisions, waypoints,
/// distance, time, speeds, failsafe/primitive/fallback steps).
std::string experimentRunsCsv(const ExperimentPlan& plan, const std::vector<RunRecord>& records);
/// CSV of every recorded path: track, variant, run, t, x, y, z, primitive_id (for the plots).
std::string experimentPathsCsv(const ExperimentPlan& plan, const std::vector<RunRecord>& records, int every_nth_step);

}  // namespace mppi::sim
