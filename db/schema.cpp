#include "db/schema.hpp"

#include <SQLiteCpp/Transaction.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace mppi::db {
namespace {

// Migration 1: the whole first schema. States and inputs are float32 BLOBs (little-endian,
// 13 / 4 / 4 floats per sample): one primitive is one row read in one step, ~10 KB instead of
// ~150 rows of 21 columns, and SQL still sees every state through the bin table, which is
// what curators query. Summary columns (duration, length, speeds) make the common filters plain SQL.
const char* const kMigration1 = R"sql(
CREATE TABLE drone_model (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  mass_kg REAL NOT NULL,
  arm_length_m REAL NOT NULL,
  torque_constant_m REAL NOT NULL,
  inertia_x_kg_m2 REAL NOT NULL,
  inertia_y_kg_m2 REAL NOT NULL,
  inertia_z_kg_m2 REAL NOT NULL,
  rotor_thrust_min_n REAL NOT NULL,
  rotor_thrust_max_n REAL NOT NULL,
  body_rate_xy_max_rad_s REAL NOT NULL,
  body_rate_z_max_rad_s REAL NOT NULL,
  gravity_m_s2 REAL NOT NULL,
  alpha_xy_m REAL NOT NULL CHECK (alpha_xy_m > 0),   -- radial bin resolution (Alg. 4)
  alpha_z_m REAL NOT NULL CHECK (alpha_z_m > 0),     -- vertical bin resolution
  bin_z_min_m REAL NOT NULL,                         -- height where bin_z = 0 starts
  range_xy_max_m REAL NOT NULL DEFAULT 0,            -- data range of the stored states
  range_z_min_m REAL NOT NULL DEFAULT 0,
  range_z_max_m REAL NOT NULL DEFAULT 0
) STRICT;

CREATE TABLE primitive (
  id INTEGER PRIMARY KEY,
  model_id INTEGER NOT NULL REFERENCES drone_model(id) ON DELETE CASCADE,
  w1_x REAL NOT NULL, w1_y REAL NOT NULL, w1_z REAL NOT NULL,  -- track waypoints, primitive frame
  w2_x REAL NOT NULL, w2_y REAL NOT NULL, w2_z REAL NOT NULL,
  w3_x REAL NOT NULL, w3_y REAL NOT NULL, w3_z REAL NOT NULL,
  duration_s REAL NOT NULL,
  time_step_s REAL NOT NULL CHECK (time_step_s > 0),
  state_count INTEGER NOT NULL CHECK (state_count >= 2),
  length_m REAL NOT NULL,
  max_speed_m_s REAL NOT NULL,
  states BLOB NOT NULL CHECK (length(states) = state_count * 52),
  rotor_thrusts BLOB NOT NULL CHECK (length(rotor_thrusts) = state_count * 16),
  controls BLOB NOT NULL CHECK (length(controls) = state_count * 16),
  solver TEXT NOT NULL DEFAULT '',
  tolerance_m REAL NOT NULL DEFAULT 0,
  seed INTEGER NOT NULL DEFAULT 0,
  compute_time_s REAL NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
) STRICT;
CREATE INDEX primitive_by_model ON primitive(model_id, duration_s);

-- Alg. 4: every state of every primitive in its (bin_xy, bin_z) cell.
CREATE TABLE primitive_bin (
  model_id INTEGER NOT NULL REFERENCES drone_model(id) ON DELETE CASCADE,
  bin_xy INTEGER NOT NULL,
  bin_z INTEGER NOT NULL,
  primitive_id INTEGER NOT NULL REFERENCES primitive(id) ON DELETE CASCADE,
  state_index INTEGER NOT NULL,
  PRIMARY KEY (model_id, bin_xy, bin_z, primitive_id, state_index)
) STRICT, WITHOUT ROWID;
CREATE INDEX primitive_bin_by_primitive ON primitive_bin(primitive_id);

CREATE VIEW primitive_summary AS
SELECT p.id, m.name AS model, p.duration_s, p.length_m, p.state_count,
       round(p.length_m / p.duration_s, 3) AS mean_speed_m_s, p.max_speed_m_s,
       round(sqrt(p.w2_x * p.w2_x + p.w2_y * p.w2_y + p.w2_z * p.w2_z), 3) AS w2_distance_m,
       (SELECT count(DISTINCT b.bin_xy || ',' || b.bin_z) FROM primitive_bin b WHERE b.primitive_id = p.id) AS bins,
       p.solver, p.seed, p.compute_time_s, p.created_at
FROM primitive p JOIN drone_model m ON m.id = p.model_id;
)sql";

// Migration 2: the bookkeeping of `mppi-db generate` (Alg. 3). One row per (model, seed) tried,
// so a rerun skips finished seeds and a failure keeps its reason; plain SQL shows both.
const char* const kMigration2 = R"sql(
CREATE TABLE generation_log (
  model_id INTEGER NOT NULL REFERENCES drone_model(id) ON DELETE CASCADE,
  seed INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('stored', 'failed')),
  reason TEXT NOT NULL DEFAULT '',
  primitive_id INTEGER REFERENCES primitive(id) ON DELETE SET NULL,
  flight_time_s REAL NOT NULL,     -- the whole track's optimal time (0 when no solution)
  solve_time_s REAL NOT NULL,
  iterations INTEGER NOT NULL,     -- IPOPT iterations, point-mass and full-model stages
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  PRIMARY KEY (model_id, seed)
) STRICT;
)sql";

// Migration 3: curation with plain SQL needs no PRAGMA. The sqlite3 shell starts with foreign
// keys off, so a curator's `DELETE FROM primitive ...` used to leave its bins behind (the cascade
// never ran): SQL over primitive_bin then counted states of primitives that were gone, and
// `mppi-db check` reported every one. Triggers fire whatever the pragma says; with foreign keys
// on, the cascade has already done their work and they delete nothing. Rows orphaned before are
// unreachable (no primitive or model refers to them) and are dropped once, here.
const char* const kMigration3 = R"sql(
DELETE FROM primitive WHERE model_id NOT IN (SELECT id FROM drone_model);
DELETE FROM primitive_bin WHERE model_id NOT IN (SELECT id FROM drone_model)
                             OR primitive_id NOT IN (SELECT id FROM primitive);
DELETE FROM generation_log WHERE model_id NOT IN (SELECT id FROM drone_model);
UPDATE generation_log SET primitive_id = NULL WHERE primitive_id NOT IN (SELECT id FROM primitive);
CREATE TRIGGER primitive_deleted AFTER DELETE ON primitive BEGIN
  DELETE FROM primitive_bin WHERE primitive_id = OLD.id;
  UPDATE generation_log SET primitive_id = NULL WHERE primitive_id = OLD.id;
END;
CREATE TRIGGER drone_model_deleted AFTER DELETE ON drone_model BEGIN
  DELETE FROM primitive WHERE model_id = OLD.id;
  DELETE FROM primitive_bin WHERE model_id = OLD.id;
  DELETE FROM generation_log WHERE model_id = OLD.id;
END;
)sql";

// Migration 4: whole-course time-optimal flights (db/course_flight.hpp), solved when a mission
// is prepared. One row per model, course and tolerance; states as the primitives' BLOBs, in the
// world frame. The model trigger is recreated so that a curator's DELETE of a model with foreign
// keys off removes its flights too.
const char* const kMigration4 = R"sql(
CREATE TABLE IF NOT EXISTS course_flight (
  id INTEGER PRIMARY KEY,
  model_id INTEGER NOT NULL REFERENCES drone_model(id) ON DELETE CASCADE,
  course TEXT NOT NULL,            -- hash of the waypoints and obstacles (db::courseKey)
  tolerance_m REAL NOT NULL CHECK (tolerance_m > 0),
  time_step_s REAL NOT NULL CHECK (time_step_s > 0),
  duration_s REAL NOT NULL,
  waypoint_count INTEGER NOT NULL CHECK (waypoint_count > 0),
  state_count INTEGER NOT NULL CHECK (state_count >= 2),
  states BLOB NOT NULL CHECK (length(states) = state_count * 52),
  waypoint_times BLOB NOT NULL CHECK (length(waypoint_times) = waypoint_count * 4),
  solver TEXT NOT NULL,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  UNIQUE (model_id, course, tolerance_m)
) STRICT;
DROP TRIGGER IF EXISTS drone_model_deleted;
CREATE TRIGGER drone_model_deleted AFTER DELETE ON drone_model BEGIN
  DELETE FROM primitive WHERE model_id = OLD.id;
  DELETE FROM primitive_bin WHERE model_id = OLD.id;
  DELETE FROM generation_log WHERE model_id = OLD.id;
  DELETE FROM course_flight WHERE model_id = OLD.id;
END;
)sql";

}  // namespace

void migrate(SQLite::Database& db) {
  const int version = db.execAndGet("PRAGMA user_version").getInt();
  if (version > kSchemaVersion)
    throw std::runtime_error("primitive database has schema version " + std::to_string(version) +
                             ", newer than this build understands (" + std::to_string(kSchemaVersion) + ")");
  if (version == kSchemaVersion) return;
  SQLite::Transaction tx(db);
  if (version < 1) db.exec(kMigration1);
  if (version < 2) db.exec(kMigration2);
  if (version < 3) db.exec(kMigration3);
  if (version < 4) db.exec(kMigration4);
  db.exec("PRAGMA user_version = " + std::to_string(kSchemaVersion));
  db.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
  tx.commit();
}

namespace {

/// "file:PATH?immutable=1" with the characters a URI path may not hold escaped.
std::string immutableUri(const std::string& path) {
  std::string uri = "file:";
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char escaped[4];
      std::snprintf(escaped, sizeof escaped, "%%%02X", static_cast<unsigned char>(c));
      uri += escaped;
    } else {
      uri += c;
    }
  }
  return uri + "?immutable=1";
}

/// Whether this process may create files beside `path` (SQLite's -wal and -shm).
bool folderWritable(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  return ::access(folder.empty() ? "." : folder.c_str(), W_OK) == 0;
}

}  // namespace

// A WAL database is read through its -shm file, which SQLite makes beside the database on the
// first read. In a folder this process may not write (a read-only volume, a root-owned folder
// under systemd's ProtectSystem) it cannot, and every read-only open failed ("attempt to write a
// readonly database"). Nothing can change such a file while no -shm exists either (a writer would
// have made one), so it is then opened immutable: read as it is, without locks or side files. A
// -shm that exists means a writer may be at work: then the usual open.
bool opensImmutable(const std::string& path) {
  return !folderWritable(path) && !std::filesystem::exists(path + "-shm");
}

int migrateIfOlder(const std::string& path) {
  int version = 0;
  {
    SQLite::Database db = openPrimitiveDatabase(path, OpenMode::kReadOnly);
    version = db.execAndGet("PRAGMA user_version").getInt();
  }
  if (version >= kSchemaVersion || ::access(path.c_str(), W_OK) != 0 || !folderWritable(path)) return 0;
  openPrimitiveDatabase(path, OpenMode::kReadWrite);  // migrates
  return version;
}

SQLite::Database openPrimitiveDatabase(const std::string& path, OpenMode mode) {
  const bool exists = std::filesystem::exists(path);
  if (!exists && mode != OpenMode::kCreate) throw std::runtime_error(path + ": no such primitive database (create it with `mppi-db init`)");
  const bool immutable = mode == OpenMode::kReadOnly && opensImmutable(path);
  const int flags = mode == OpenMode::kReadOnly ? SQLite::OPEN_READONLY | (immutable ? SQLite::OPEN_URI : 0)
                    : mode == OpenMode::kCreate ? SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE
                                                : SQLite::OPEN_READWRITE;
  try {
    SQLite::Database db(immutable ? immutableUri(path) : path, flags, kBusyTimeoutMs);
    db.exec("PRAGMA foreign_keys = ON");
    // Reading the header is where a corrupt or non-SQLite file fails.
    const int app = db.execAndGet("PRAGMA application_id").getInt();
    const int tables = db.execAndGet("SELECT count(*) FROM sqlite_schema WHERE type = 'table'").getInt();
    if (app != kApplicationId && (app != 0 || tables > 0))
      throw std::runtime_error(path + ": not an mppi primitive database (application_id " + std::to_string(app) + ")");
    if (mode != OpenMode::kReadOnly) {
      db.exec("PRAGMA journal_mode = WAL");
      migrate(db);
    } else if (tables == 0) {  // an empty or new file: no version to migrate from
      throw std::runtime_error(path + ": empty, not a primitive database yet (create one: mppi-db --db " + path +
                               " init)");
    } else if (const int v = db.execAndGet("PRAGMA user_version").getInt();
               v < kOldestReadableSchemaVersion || v > kSchemaVersion) {
      throw std::runtime_error(path + ": schema version " + std::to_string(v) + " (this build reads " +
                               std::to_string(kOldestReadableSchemaVersion) + " to " + std::to_string(kSchemaVersion) +
                               (v > kSchemaVersion ? ")" : "; open it read-write to migrate)"));
    }
    return db;
  } catch (const SQLite::Exception& e) {
    throw std::runtime_error(path + ": cannot open as a primitive database: " + e.what());
  }
}

}  // namespace mppi::db
