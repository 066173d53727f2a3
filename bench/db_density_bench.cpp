// Database density (issue 11): how closely the primitive Alg. 6 returns passes the third
// waypoint of unseen triplets, and how long the query takes in process, for the first N
// primitives of a model in a database (N = each --counts value; a copy of the file is cut to
// N, so one database with the most primitives answers every row).
#include <unistd.h>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "client/latency_stats.hpp"
#include "core/track.hpp"
#include "db/primitive_index.hpp"
#include "db/schema.hpp"

int main(int argc, char** argv) {
  using namespace mppi;
  using Clock = std::chrono::steady_clock;
  namespace fs = std::filesystem;
  CLI::App app{"db_density_bench: Alg. 6's miss at w3 and query latency against the number of primitives"};
  std::string path = "data/primitives.db", model = "thesis-sim";
  std::vector<int> counts = {250, 500, 1000};
  std::vector<std::string> track_files = {"data/tracks/eval-1.json", "data/tracks/eval-2.json",
                                          "data/tracks/eval-3.json", "data/tracks/eval-4.json"};
  int generated = 4, repeats = 200;
  app.add_option("--db", path, "primitive database")->capture_default_str()->check(CLI::ExistingFile);
  app.add_option("--model", model, "drone model")->capture_default_str();
  app.add_option("--counts", counts, "primitive counts to measure (the first N by id)")->capture_default_str();
  app.add_option("--track", track_files, "tracks whose consecutive triplets are queried")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  app.add_option("--generated-tracks", generated, "plus this many generated 11-waypoint tracks (seeds 201, 202, ...)")
      ->capture_default_str();
  app.add_option("--repeats", repeats, "timed queries per triplet")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  CLI11_PARSE(app, argc, argv);

  std::vector<std::array<core::Vec3, 3>> triplets;
  std::vector<core::Track> tracks;
  for (const auto& f : track_files) tracks.push_back(core::loadTrack(f));
  for (int i = 0; i < generated; ++i) tracks.push_back(core::generateTrack(core::TrackGeneratorParams{}, 201 + i));
  for (const auto& t : tracks)
    for (size_t i = 0; i + 2 < t.waypoints.size(); ++i)
      triplets.push_back({t.waypoints[i], t.waypoints[i + 1], t.waypoints[i + 2]});

  std::printf("%s, model %s, %zu triplets of %zu unseen tracks, %d timed queries each\n\n", path.c_str(), model.c_str(),
              triplets.size(), tracks.size(), repeats);
  std::printf(
      "| primitives | from a bin | neighbour bin | fallback | miss at w3 median [m] | p90 [m] | query p50 [us] | p99 "
      "[us] |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
  const std::string copy =
      (fs::temp_directory_path() / ("mppi-density-" + std::to_string(::getpid()) + ".db")).string();
  for (int n : counts) {
    fs::remove(copy);
    {
      SQLite::Database src(path, SQLite::OPEN_READONLY);
      src.backup(copy.c_str(), SQLite::Database::Save);
    }
    int kept = 0;
    {
      SQLite::Database db(copy, SQLite::OPEN_READWRITE);
      db.exec("PRAGMA foreign_keys = ON");
      SQLite::Statement cut(
          db,
          "DELETE FROM primitive WHERE model_id = (SELECT id FROM drone_model WHERE name = ?1) AND id NOT IN "
          "(SELECT p.id FROM primitive p JOIN drone_model m ON p.model_id = m.id WHERE m.name = ?1 "
          "ORDER BY p.id LIMIT ?2)");
      cut.bind(1, model);
      cut.bind(2, n);
      cut.exec();
      SQLite::Statement count(
          db, "SELECT COUNT(*) FROM primitive p JOIN drone_model m ON p.model_id = m.id WHERE m.name = ?");
      count.bind(1, model);
      if (count.executeStep()) kept = count.getColumn(0).getInt();
    }
    SQLite::Database db = db::openPrimitiveDatabase(copy, db::OpenMode::kReadOnly);
    const auto index = db::PrimitiveIndex::load(db);
    std::vector<double> miss, latency;
    int bin = 0, neighbour = 0, fallback = 0;
    for (const auto& t : triplets) {
      const auto r = index->query(model, t[0], t[1], t[2]);
      bin += r.source == db::QuerySource::kBin;
      neighbour += r.source == db::QuerySource::kNeighbourBin;
      fallback += r.source == db::QuerySource::kLinearInterpolation;
      if (r.source != db::QuerySource::kLinearInterpolation) miss.push_back(r.w3_distance_m);
      for (int k = 0; k < repeats; ++k) {
        const auto t0 = Clock::now();
        const auto again = index->query(model, t[0], t[1], t[2]);
        latency.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
        if (again.primitive_id != r.primitive_id) std::fprintf(stderr, "db_density_bench: query not deterministic\n");
      }
    }
    std::printf("| %d | %d | %d | %d | %.2f | %.2f | %.1f | %.1f |\n", kept, bin, neighbour, fallback,
                client::percentile(miss, 50), client::percentile(miss, 90), 1e6 * client::percentile(latency, 50),
                1e6 * client::percentile(latency, 99));
    std::fflush(stdout);
  }
  fs::remove(copy);
  return 0;
}
