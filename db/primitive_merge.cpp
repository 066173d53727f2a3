#include "db/primitive_merge.hpp"

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>

#include <filesystem>
#include <map>
#include <ostream>
#include <stdexcept>

#include "db/course_flight.hpp"
#include "db/schema.hpp"

namespace mppi::db {
namespace {

// What must agree for two models of one name to share bins: the physics and Alg. 4's grid.
const char* const kModelIdentity[] = {"mass_kg",
                                      "arm_length_m",
                                      "torque_constant_m",
                                      "inertia_x_kg_m2",
                                      "inertia_y_kg_m2",
                                      "inertia_z_kg_m2",
                                      "rotor_thrust_min_n",
                                      "rotor_thrust_max_n",
                                      "body_rate_xy_max_rad_s",
                                      "body_rate_z_max_rad_s",
                                      "gravity_m_s2",
                                      "alpha_xy_m",
                                      "alpha_z_m",
                                      "bin_z_min_m"};
const char* const kModelColumns =
    "name, mass_kg, arm_length_m, torque_constant_m, inertia_x_kg_m2, inertia_y_kg_m2, inertia_z_kg_m2, "
    "rotor_thrust_min_n, rotor_thrust_max_n, body_rate_xy_max_rad_s, body_rate_z_max_rad_s, gravity_m_s2, "
    "alpha_xy_m, alpha_z_m, bin_z_min_m, range_xy_max_m, range_z_min_m, range_z_max_m";
// Everything of a primitive but its id and model: provenance and creation time travel with it.
const char* const kPrimitiveColumns =
    "w1_x, w1_y, w1_z, w2_x, w2_y, w2_z, w3_x, w3_y, w3_z, duration_s, time_step_s, state_count, length_m, "
    "max_speed_m_s, states, rotor_thrusts, controls, solver, tolerance_m, seed, compute_time_s, created_at";

/// Source model id -> target model id, adding the models the target lacks.
std::map<std::int64_t, std::int64_t> mapModels(SQLite::Database& db, const std::string& source, MergeSummary& summary) {
  std::map<std::int64_t, std::int64_t> ids;
  SQLite::Statement models(db, "SELECT id, name FROM src.drone_model");
  while (models.executeStep()) {
    const std::int64_t src_id = models.getColumn(0).getInt64();
    const std::string name = models.getColumn(1).getString();
    SQLite::Statement find(db, "SELECT id FROM main.drone_model WHERE name = ?");
    find.bind(1, name);
    if (!find.executeStep()) {
      SQLite::Statement add(db, std::string("INSERT INTO main.drone_model (") + kModelColumns + ") SELECT " +
                                    kModelColumns + " FROM src.drone_model WHERE id = ?");
      add.bind(1, src_id);
      add.exec();
      ids[src_id] = db.getLastInsertRowid();
      ++summary.models_added;
      continue;
    }
    const std::int64_t dst_id = find.getColumn(0).getInt64();
    for (const char* column : kModelIdentity) {
      SQLite::Statement same(db, std::string("SELECT a.") + column + ", b." + column +
                                     " FROM main.drone_model a, src.drone_model b WHERE a.id = ? AND b.id = ?");
      same.bind(1, dst_id);
      same.bind(2, src_id);
      same.executeStep();
      if (same.getColumn(0).getDouble() != same.getColumn(1).getDouble())
        throw std::runtime_error(source + ": model '" + name + "' has " + column + " " + same.getColumn(1).getString() +
                                 " where the target has " + same.getColumn(0).getString() +
                                 "; merge refuses to mix their bins (reindex one of them first)");
    }
    // Primitives start at the origin, so 0 lies in every range and min/max over the files is exact.
    SQLite::Statement range(
        db,
        "UPDATE main.drone_model SET "
        "range_xy_max_m = max(range_xy_max_m, (SELECT range_xy_max_m FROM src.drone_model WHERE id = ?2)), "
        "range_z_min_m = min(range_z_min_m, (SELECT range_z_min_m FROM src.drone_model WHERE id = ?2)), "
        "range_z_max_m = max(range_z_max_m, (SELECT range_z_max_m FROM src.drone_model WHERE id = ?2)) "
        "WHERE id = ?1");
    range.bind(1, dst_id);
    range.bind(2, src_id);
    range.exec();
    ids[src_id] = dst_id;
  }
  return ids;
}

/// The target's copy of a source primitive, or 0: a generated one by (model, solver, tolerance,
/// seed), an imported one (seed 0) by its states.
std::int64_t existingCopy(SQLite::Database& db, std::int64_t model_id, std::int64_t src_primitive) {
  SQLite::Statement q(
      db,
      "SELECT d.id FROM main.primitive d, src.primitive s WHERE s.id = ?2 AND d.model_id = ?1 AND "
      "CASE WHEN s.seed != 0 THEN d.seed = s.seed AND d.solver = s.solver AND d.tolerance_m = s.tolerance_m "
      "ELSE d.seed = 0 AND d.states = s.states END LIMIT 1");
  q.bind(1, model_id);
  q.bind(2, src_primitive);
  return q.executeStep() ? q.getColumn(0).getInt64() : 0;
}

void mergeOne(SQLite::Database& db, const std::string& source, MergeSummary& summary, std::ostream& progress) {
  {
    // Refuses anything that is not a primitive database of this schema, before attaching it.
    SQLite::Database checked = openPrimitiveDatabase(source, OpenMode::kReadOnly);
  }
  SQLite::Statement attach(db, "ATTACH DATABASE ? AS src");
  attach.bind(1, source);
  attach.exec();
  const MergeSummary before = summary;
  try {
    SQLite::Transaction tx(db);
    const auto models = mapModels(db, source, summary);
    std::map<std::int64_t, std::int64_t> primitive_ids;  // source -> target
    SQLite::Statement primitives(db, "SELECT id, model_id FROM src.primitive ORDER BY id");
    while (primitives.executeStep()) {
      const std::int64_t src_id = primitives.getColumn(0).getInt64();
      const std::int64_t model_id = models.at(primitives.getColumn(1).getInt64());
      if (const std::int64_t copy = existingCopy(db, model_id, src_id); copy != 0) {
        primitive_ids[src_id] = copy;
        ++summary.duplicates;
        continue;
      }
      SQLite::Statement insert(db, std::string("INSERT INTO main.primitive (model_id, ") + kPrimitiveColumns +
                                       ") SELECT ?, " + kPrimitiveColumns + " FROM src.primitive WHERE id = ?");
      insert.bind(1, model_id);
      insert.bind(2, src_id);
      insert.exec();
      const std::int64_t dst_id = db.getLastInsertRowid();
      // The same model parameters and grid (checked above): the source's bins are the target's.
      SQLite::Statement bins(db,
                             "INSERT INTO main.primitive_bin (model_id, bin_xy, bin_z, primitive_id, state_index) "
                             "SELECT ?, bin_xy, bin_z, ?, state_index FROM src.primitive_bin WHERE primitive_id = ?");
      bins.bind(1, model_id);
      bins.bind(2, dst_id);
      bins.bind(3, src_id);
      bins.exec();
      primitive_ids[src_id] = dst_id;
      ++summary.added;
    }
    SQLite::Statement log(
        db,
        "SELECT model_id, seed, status, reason, primitive_id, flight_time_s, solve_time_s, iterations, "
        "created_at FROM src.generation_log");
    while (log.executeStep()) {
      // A seed tried in two files keeps its stored row over a failed one.
      SQLite::Statement put(
          db,
          "INSERT INTO main.generation_log (model_id, seed, status, reason, primitive_id, flight_time_s, "
          "solve_time_s, iterations, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) "
          "ON CONFLICT (model_id, seed) DO UPDATE SET status = excluded.status, reason = excluded.reason, "
          "primitive_id = excluded.primitive_id, flight_time_s = excluded.flight_time_s, "
          "solve_time_s = excluded.solve_time_s, iterations = excluded.iterations, "
          "created_at = excluded.created_at "
          "WHERE generation_log.status = 'failed' AND excluded.status = 'stored'");
      put.bind(1, models.at(log.getColumn(0).getInt64()));
      put.bind(2, log.getColumn(1).getInt64());
      put.bind(3, log.getColumn(2).getString());
      put.bind(4, log.getColumn(3).getString());
      if (log.getColumn(4).isNull()) {
        put.bind(5);
      } else {
        const auto it = primitive_ids.find(log.getColumn(4).getInt64());
        if (it == primitive_ids.end())
          put.bind(5);
        else
          put.bind(5, it->second);
      }
      put.bind(6, log.getColumn(5).getDouble());
      put.bind(7, log.getColumn(6).getDouble());
      put.bind(8, log.getColumn(7).getInt());
      put.bind(9, log.getColumn(8).getString());
      summary.log_rows += put.exec();
    }
    // Course flights (schema 4; an older source has none): one per model, course and tolerance,
    // the target's kept where both have one.
    if (hasCourseFlightTable(db, "src")) {
      for (const auto& [src_model, dst_model] : models) {
        SQLite::Statement flights(
            db,
            "INSERT INTO main.course_flight (model_id, course, tolerance_m, time_step_s, duration_s, waypoint_count, "
            "state_count, states, waypoint_times, solver, created_at) SELECT ?1, course, tolerance_m, time_step_s, "
            "duration_s, waypoint_count, state_count, states, waypoint_times, solver, created_at "
            "FROM src.course_flight WHERE model_id = ?2 ORDER BY id "
            "ON CONFLICT (model_id, course, tolerance_m) DO NOTHING");
        flights.bind(1, dst_model);
        flights.bind(2, src_model);
        summary.course_flights += flights.exec();
      }
    }
    tx.commit();
  } catch (...) {
    summary = before;
    db.exec("DETACH DATABASE src");
    throw;
  }
  db.exec("DETACH DATABASE src");
  progress << "merge: " << source << ": " << summary.added - before.added << " added, "
           << summary.duplicates - before.duplicates << " already present, " << summary.log_rows - before.log_rows
           << " log rows, " << summary.course_flights - before.course_flights << " course flights\n"
           << std::flush;
}

}  // namespace

MergeSummary mergeDatabases(const std::string& target, const std::vector<std::string>& sources,
                            std::ostream& progress) {
  if (sources.empty()) throw std::runtime_error("merge: no source databases given");
  namespace fs = std::filesystem;
  for (const std::string& s : sources) {
    if (!fs::exists(s)) throw std::runtime_error(s + ": no such primitive database");
    if (fs::exists(target) && fs::equivalent(s, target))
      throw std::runtime_error(s + " is the target itself (--db); merge it into another file");
  }
  SQLite::Database db = openPrimitiveDatabase(target, OpenMode::kCreate);
  MergeSummary summary;
  for (const std::string& s : sources) mergeOne(db, s, summary, progress);
  return summary;
}

}  // namespace mppi::db
