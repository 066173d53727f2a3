#include "sim_client/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mppi::sim {

std::vector<Variant> standardVariants() {
  using core::MppiSettings;
  return {
      {"linear",
       "linear waypoint reference (thesis 5.3)",
       [](MppiSettings& s) { s.reference = core::ReferenceKind::kLinear; },
       {"reference"}},
      {"primitive",
       "primitive reference, full state (Table 5.3)",
       [](MppiSettings& s) { s.reference = core::ReferenceKind::kPrimitive; },
       {"reference"}},
      {"primitive-position",
       "primitive reference, position only (Table 5.4)",
       [](MppiSettings& s) {
         s.reference = core::ReferenceKind::kPrimitive;
         s.costs.primitive.orientation = s.costs.primitive.velocity = s.costs.primitive.body_rate = 0.0f;
       },
       {"reference", "primitive_orientation_weight", "primitive_velocity_weight", "primitive_body_rate_weight"}},
      {"primitive-repeat-last",
       "primitive reference without database inputs (Table 5.5)",
       [](MppiSettings& s) {
         s.reference = core::ReferenceKind::kPrimitive;
         s.input_init = core::InputInit::kRepeatLast;
       },
       {"reference", "input_init"}},
  };
}

std::vector<Variant> selectVariants(const std::string& names) {
  const std::vector<Variant> all = standardVariants();
  std::vector<Variant> chosen;
  std::stringstream list(names);
  std::string name;
  while (std::getline(list, name, ',')) {
    if (name.empty()) continue;
    auto it = std::find_if(all.begin(), all.end(), [&](const Variant& v) { return v.name == name; });
    if (it == all.end()) {
      std::string known;
      for (const auto& v : all) known += (known.empty() ? "" : ", ") + v.name;
      throw std::invalid_argument("unknown variant '" + name + "' (known: " + known + ")");
    }
    chosen.push_back(*it);
  }
  if (chosen.empty()) throw std::invalid_argument("no variant chosen");
  return chosen;
}

std::vector<RunRecord> runExperiment(const std::shared_ptr<grpc::Channel>& channel, const ExperimentPlan& plan,
                                     const std::function<void(int, int)>& progress) {
  std::vector<RunRecord> records;
  for (int t = 0; t < static_cast<int>(plan.tracks.size()); ++t)
    for (int v = 0; v < static_cast<int>(plan.variants.size()); ++v)
      for (int r = 0; r < plan.runs; ++r) records.push_back({t, v, r, false, {}, {}});
  const int total = static_cast<int>(records.size());
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    for (int i = next++; i < total; i = next++) {
      RunRecord& rec = records[static_cast<size_t>(i)];
      const Variant& variant = plan.variants[static_cast<size_t>(rec.variant)];
      FlightOptions options = plan.base;
      variant.apply(options.settings);
      for (const auto& name : variant.settings)
        if (std::find(options.overrides.begin(), options.overrides.end(), name) == options.overrides.end())
          options.overrides.push_back(name);
      options.client_name = "mppi-experiment/" + variant.name;
      rec.ran = flyTrack(channel, plan.tracks[static_cast<size_t>(rec.track)], options,
                         plan.first_seed + static_cast<std::uint64_t>(rec.run), &rec.result, &rec.error);
      const int finished = ++done;
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (progress) progress(finished, total);
    }
  };
  std::vector<std::thread> workers;
  for (int w = 0; w < std::max(1, std::min(plan.parallel, total)); ++w) workers.emplace_back(worker);
  for (auto& w : workers) w.join();
  return records;
}

namespace {

/// The runs that ran, as [track][variant], gathered once (a FlightResult carries its whole path
/// and per-step latencies, so every table reads from this one copy).
std::vector<std::vector<std::vector<FlightResult>>> groupRuns(const ExperimentPlan& plan,
                                                              const std::vector<RunRecord>& records) {
  std::vector<std::vector<std::vector<FlightResult>>> grouped(
      plan.tracks.size(), std::vector<std::vector<FlightResult>>(plan.variants.size()));
  for (const auto& r : records)
    if (r.ran) grouped[static_cast<size_t>(r.track)][static_cast<size_t>(r.variant)].push_back(r.result);
  return grouped;
}

double meanLapTime(const std::vector<FlightResult>& runs) {
  std::vector<double> t;
  for (const auto& r : runs) t.push_back(r.time_s);
  return meanStd(t).mean;
}

double successShare(const std::vector<FlightResult>& runs) {
  if (runs.empty()) return 0.0;
  return static_cast<double>(std::count_if(runs.begin(), runs.end(), [](const FlightResult& r) { return r.success; })) /
         static_cast<double>(runs.size());
}

}  // namespace

std::string experimentMarkdown(const ExperimentPlan& plan, const std::vector<RunRecord>& records,
                               const std::vector<TimeOptimal>& optimal) {
  std::string md;
  char buf[768];
  const int tracks = static_cast<int>(plan.tracks.size());
  const int variants = static_cast<int>(plan.variants.size());
  const auto grouped = groupRuns(plan, records);
  auto resultsOf = [&grouped](int track, int variant) -> const std::vector<FlightResult>& {
    return grouped[static_cast<size_t>(track)][static_cast<size_t>(variant)];
  };
  md +=
      "| track | variant | runs | successful [%] | waypoints passed | distance [m] | time [s] | speed [m/s] | "
      "max speed [m/s] | collisions | time-optimal [s] | lap / time-optimal |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (int t = 0; t < tracks; ++t) {
    for (int v = 0; v < variants; ++v) {
      const auto& runs = resultsOf(t, v);
      // summaryRow gives "| track | runs | ... | collisions |": put the variant after the track.
      std::string row = summaryRow(plan.tracks[static_cast<size_t>(t)].name, runs);
      const size_t second_bar = row.find('|', 1);
      row.insert(second_bar + 1, " " + plan.variants[static_cast<size_t>(v)].name + " |");
      row.erase(row.find_last_not_of(" \n") + 1);
      const auto& opt = optimal[static_cast<size_t>(t)];
      if (opt.time_s && !runs.empty())
        std::snprintf(buf, sizeof buf, " %.3f | %.2f |\n", *opt.time_s, meanLapTime(runs) / *opt.time_s);
      else if (opt.time_s)  // no run flew: the time stands, the ratio has nothing to compare
        std::snprintf(buf, sizeof buf, " %.3f | - |\n", *opt.time_s);
      else
        std::snprintf(buf, sizeof buf, " %s | - |\n", opt.note.c_str());
      md += row + buf;
    }
  }
  // Per variant: the free tracks (those with a time-optimal flight) for speed, the obstacle
  // tracks for collisions and waypoints passed, as issue 11 states its targets.
  std::string free_md =
      "\nPer variant, over the tracks without obstacles that have a time-optimal flight (a track's lap time: the "
      "mean of its runs):\n\n| variant | successful [%] | worst track [%] | mean lap / time-optimal | lap time vs " +
      plan.variants.front().name + " |\n| --- | --- | --- | --- | --- |\n";
  std::string obstacle_md =
      "\nPer variant, over the tracks with obstacles (time-optimal: around them, db/trajopt):\n\n"
      "| variant | successful [%] | collisions | waypoints passed [%] | mean lap / time-optimal |\n"
      "| --- | --- | --- | --- | --- |\n";
  bool any_obstacles = false, any_free = false;
  for (int v = 0; v < variants; ++v) {
    double ratio_sum = 0.0, vs_first_sum = 0.0, success_sum = 0.0, worst = 1.0, obstacle_ratio_sum = 0.0;
    int free_tracks = 0, vs_first_count = 0, collisions = 0, obstacle_runs = 0, obstacle_success = 0;
    int obstacle_timed_tracks = 0;
    long passed = 0, total_waypoints = 0;
    for (int t = 0; t < tracks; ++t) {
      const auto& runs = resultsOf(t, v);
      if (runs.empty()) continue;
      const auto& opt = optimal[static_cast<size_t>(t)];
      if (!plan.tracks[static_cast<size_t>(t)].obstacles.empty()) {
        any_obstacles = true;
        for (const auto& r : runs) {
          collisions += r.collisions;
          obstacle_success += r.success ? 1 : 0;
          passed += r.waypoints_passed;
          total_waypoints += r.waypoints_total;
        }
        obstacle_runs += static_cast<int>(runs.size());
        if (opt.time_s) {
          obstacle_ratio_sum += meanLapTime(runs) / *opt.time_s;
          ++obstacle_timed_tracks;
        }
        continue;
      }
      if (!opt.time_s) continue;
      ++free_tracks;
      success_sum += successShare(runs);
      worst = std::min(worst, successShare(runs));
      ratio_sum += meanLapTime(runs) / *opt.time_s;
      const auto& first = resultsOf(t, 0);
      if (!first.empty()) {
        vs_first_sum += meanLapTime(runs) / meanLapTime(first);
        ++vs_first_count;
      }
    }
    const char* name = plan.variants[static_cast<size_t>(v)].name.c_str();
    if (free_tracks > 0) {
      char vs_first[32] = "-";
      if (vs_first_count)
        std::snprintf(vs_first, sizeof vs_first, "%+.1f %%", 100.0 * (vs_first_sum / vs_first_count - 1.0));
      std::snprintf(buf, sizeof buf, "| %s | %.1f | %.0f | %.2fx | %s |\n", name, 100.0 * success_sum / free_tracks,
                    100.0 * worst, ratio_sum / free_tracks, vs_first);
      free_md += buf;
      any_free = true;
    }
    if (obstacle_runs > 0) {
      char ratio[32] = "-";
      if (obstacle_timed_tracks)
        std::snprintf(ratio, sizeof ratio, "%.2fx", obstacle_ratio_sum / obstacle_timed_tracks);
      std::snprintf(buf, sizeof buf, "| %s | %.1f | %d | %.1f | %s |\n", name, 100.0 * obstacle_success / obstacle_runs,
                    collisions,
                    total_waypoints ? 100.0 * static_cast<double>(passed) / static_cast<double>(total_waypoints) : 0.0,
                    ratio);
      obstacle_md += buf;
    }
  }
  if (any_free) md += free_md;
  if (any_obstacles) md += obstacle_md;
  md += "\nStep latency per variant (client round trip, server solve; the steps that queried the database):\n\n";
  for (int v = 0; v < variants; ++v) {
    std::vector<FlightResult> all;
    for (int t = 0; t < tracks; ++t) {
      const auto& runs = resultsOf(t, v);
      all.insert(all.end(), runs.begin(), runs.end());
    }
    md += "- " + plan.variants[static_cast<size_t>(v)].name + ": " + latencyLine(all) + "\n";
  }
  int failed_sessions = 0;
  for (const auto& r : records) failed_sessions += r.ran ? 0 : 1;
  if (failed_sessions > 0)
    md += "\n" + std::to_string(failed_sessions) + " sessions could not run (see the CSV's error column).\n";
  return md;
}

std::string experimentRunsCsv(const ExperimentPlan& plan, const std::vector<RunRecord>& records) {
  std::string csv =
      "track,variant,run,seed,ran,success,crash,collisions,waypoints_passed,waypoints_total,distance_m,time_s,"
      "speed_mean_m_s,speed_std_m_s,speed_max_m_s,failsafe_steps,primitive_steps,fallback_steps,"
      "reference_distance_mean_m,reference_distance_std_m,reference_distance_max_m,failovers,longest_resume_s,"
      "solve_p50_us,solve_p99_us,error\n";
  char buf[512];
  for (const auto& r : records) {
    const FlightResult& f = r.result;
    std::string error = r.error;
    std::replace(error.begin(), error.end(), ',', ';');
    std::replace(error.begin(), error.end(), '\n', ' ');
    const std::uint64_t seed = plan.first_seed + static_cast<std::uint64_t>(r.run);
    std::snprintf(buf, sizeof buf,
                  "%s,%s,%d,%" PRIu64
                  ",%d,%d,%s,%d,%d,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%d,%d,%d,%.3f,%.3f,%.3f,%d,%.4f,%.1f,%.1f,",
                  plan.tracks[static_cast<size_t>(r.track)].name.c_str(),
                  plan.variants[static_cast<size_t>(r.variant)].name.c_str(), r.run, seed, r.ran ? 1 : 0,
                  f.success ? 1 : 0, f.crash.c_str(), f.collisions, f.waypoints_passed, f.waypoints_total, f.distance_m,
                  f.time_s, f.speed_mean_m_s, f.speed_std_m_s, f.speed_max_m_s, f.failsafe_steps, f.primitive_steps,
                  f.fallback_steps, f.reference_distance_mean_m, f.reference_distance_std_m, f.reference_distance_max_m,
                  f.failovers, f.longest_resume_s, 1e6 * percentile(f.solve_s, 50), 1e6 * percentile(f.solve_s, 99));
    csv += buf + error + "\n";
  }
  return csv;
}

std::string experimentPathsCsv(const ExperimentPlan& plan, const std::vector<RunRecord>& records, int every_nth_step) {
  std::string csv = "track,variant,run,t_s,x,y,z,primitive_id\n";
  char buf[256];
  const size_t stride = static_cast<size_t>(std::max(1, every_nth_step));
  for (const auto& r : records) {
    const auto& path = r.result.path;
    for (size_t k = 0; k < path.size(); ++k) {
      if (k % stride != 0 && k + 1 != path.size()) continue;
      const PathSample& s = path[k];
      std::snprintf(buf, sizeof buf, "%s,%s,%d,%.3f,%.3f,%.3f,%.3f,%lld\n",
                    plan.tracks[static_cast<size_t>(r.track)].name.c_str(),
                    plan.variants[static_cast<size_t>(r.variant)].name.c_str(), r.run, s.t_s, s.position.x,
                    s.position.y, s.position.z, static_cast<long long>(s.primitive_id));
      csv += buf;
    }
  }
  return csv;
}

}  // namespace mppi::sim
