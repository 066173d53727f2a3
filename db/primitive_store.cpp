#include "db/primitive_store.hpp"

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <stdexcept>

#include "core/state_bounds.hpp"
#include "db/resampling.hpp"

namespace mppi::db {
namespace {

static_assert(sizeof(core::State) == 13 * sizeof(float), "State must pack as 13 floats");
static_assert(sizeof(core::Control) == 4 * sizeof(float), "Control must pack as 4 floats");
static_assert(sizeof(RotorThrusts) == 4 * sizeof(float), "rotor thrusts must pack as 4 floats");

void validateRaw(const RawPrimitive& raw) {
  const Primitive& p = raw.primitive;
  if (p.states.size() < 2) throw std::invalid_argument("primitive needs at least two states");
  if (!raw.times.empty() && raw.times.size() != p.states.size())
    throw std::invalid_argument("primitive: times and states differ in length");
  if (!p.rotor_thrusts.empty() && p.rotor_thrusts.size() != p.states.size())
    throw std::invalid_argument("primitive: rotor_thrusts and states differ in length");
  if (!p.controls.empty() && p.controls.size() != p.states.size())
    throw std::invalid_argument("primitive: controls and states differ in length");
  const std::string implausible = implausibleSamples(p);
  if (!implausible.empty()) throw std::invalid_argument("primitive: " + implausible);
  for (const auto& w : p.waypoints)
    if (!std::isfinite(w.x + w.y + w.z)) throw std::invalid_argument("primitive: waypoints must be finite");
}

ModelRecord readModel(SQLite::Statement& q) {
  ModelRecord m;
  m.id = q.getColumn(0).getInt64();
  auto f = [&](int c) { return static_cast<float>(q.getColumn(c).getDouble()); };
  m.drone.name = q.getColumn(1).getString();
  m.drone.mass_kg = f(2);
  m.drone.arm_length_m = f(3);
  m.drone.torque_constant_m = f(4);
  m.drone.inertia_kg_m2 = {f(5), f(6), f(7)};
  m.drone.rotor_thrust_min_n = f(8);
  m.drone.rotor_thrust_max_n = f(9);
  m.drone.body_rate_xy_max_rad_s = f(10);
  m.drone.body_rate_z_max_rad_s = f(11);
  m.drone.gravity_m_s2 = f(12);
  m.bins = {f(13), f(14), f(15)};
  m.range_xy_max_m = f(16);
  m.range_z_min_m = f(17);
  m.range_z_max_m = f(18);
  return m;
}

const char* const kModelColumns =
    "id, name, mass_kg, arm_length_m, torque_constant_m, inertia_x_kg_m2, inertia_y_kg_m2, inertia_z_kg_m2, "
    "rotor_thrust_min_n, rotor_thrust_max_n, body_rate_xy_max_rad_s, body_rate_z_max_rad_s, gravity_m_s2, "
    "alpha_xy_m, alpha_z_m, bin_z_min_m, range_xy_max_m, range_z_min_m, range_z_max_m";

}  // namespace

void decodeSamples(const void* states, int states_bytes, const void* rotors, int rotor_bytes, const void* controls,
                   int control_bytes, Primitive* out) {
  const size_t n = static_cast<size_t>(states_bytes) / sizeof(core::State);
  if (states_bytes % sizeof(core::State) != 0 || rotor_bytes != static_cast<int>(n * sizeof(RotorThrusts)) ||
      control_bytes != static_cast<int>(n * sizeof(core::Control)))
    throw std::runtime_error("primitive row has inconsistent sample blobs");
  out->states.resize(n);
  out->rotor_thrusts.resize(n);
  out->controls.resize(n);
  std::memcpy(out->states.data(), states, n * sizeof(core::State));
  std::memcpy(out->rotor_thrusts.data(), rotors, n * sizeof(RotorThrusts));
  std::memcpy(out->controls.data(), controls, n * sizeof(core::Control));
}

std::string implausibleSamples(const Primitive& p) {
  // The server's bounds on a client's state (core/state_bounds.hpp); the quaternion's tolerance is
  // wider than a request's because a stored row went through the resampling's interpolation.
  constexpr float kQuatTolerance = 1e-2f;
  const auto kMaxPositionM = static_cast<float>(core::kMaxAbsPositionM);
  const auto kMaxSpeed = static_cast<float>(core::kMaxSpeedMS);
  const auto kMaxBodyRate = static_cast<float>(core::kMaxBodyRateRadS);
  for (size_t i = 0; i < p.states.size(); ++i) {
    const core::State& s = p.states[i];
    const std::string at = "state " + std::to_string(i) + ": ";
    if (!core::allFinite(s)) return at + "not finite";
    const core::Vec3 x = s.position;
    if (std::fabs(x.x) > kMaxPositionM || std::fabs(x.y) > kMaxPositionM || std::fabs(x.z) > kMaxPositionM)
      return at + "position beyond +-" + std::to_string(static_cast<int>(kMaxPositionM)) + " m";
    if (core::norm(s.velocity) > kMaxSpeed)
      return at + "speed above " + std::to_string(static_cast<int>(kMaxSpeed)) + " m/s";
    if (core::norm(s.body_rate) > kMaxBodyRate)
      return at + "body rate above " + std::to_string(static_cast<int>(kMaxBodyRate)) + " rad/s";
    if (std::fabs(std::sqrt(core::dot(s.orientation, s.orientation)) - 1.0f) > kQuatTolerance)
      return at + "orientation is not a unit quaternion";
  }
  for (size_t i = 0; i < p.controls.size(); ++i) {
    const core::Control& u = p.controls[i];
    if (!std::isfinite(u.thrust + u.body_rate.x + u.body_rate.y + u.body_rate.z))
      return "control " + std::to_string(i) + ": not finite";
  }
  for (size_t i = 0; i < p.rotor_thrusts.size(); ++i)
    for (float t : p.rotor_thrusts[i])
      if (!std::isfinite(t)) return "rotor thrusts " + std::to_string(i) + ": not finite";
  return "";
}

PrimitiveStore::PrimitiveStore(const std::string& path, OpenMode mode) : db_(openPrimitiveDatabase(path, mode)) {}

std::int64_t PrimitiveStore::putModel(const core::DroneParameters& d, const BinParams& b) {
  const std::string error = core::validateDroneParameters(d);
  if (!error.empty()) throw std::invalid_argument("model " + d.name + ": " + error);
  if (!(b.alpha_xy_m > 0.0f) || !(b.alpha_z_m > 0.0f) || !std::isfinite(b.z_min_m))
    throw std::invalid_argument("model " + d.name + ": bin resolutions must be > 0");
  SQLite::Statement q(db_,
                      "INSERT INTO drone_model (name, mass_kg, arm_length_m, torque_constant_m, inertia_x_kg_m2, "
                      "inertia_y_kg_m2, inertia_z_kg_m2, rotor_thrust_min_n, rotor_thrust_max_n, "
                      "body_rate_xy_max_rad_s, body_rate_z_max_rad_s, gravity_m_s2, alpha_xy_m, alpha_z_m, bin_z_min_m) "
                      "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?) ON CONFLICT(name) DO UPDATE SET "
                      "mass_kg=excluded.mass_kg, arm_length_m=excluded.arm_length_m, "
                      "torque_constant_m=excluded.torque_constant_m, inertia_x_kg_m2=excluded.inertia_x_kg_m2, "
                      "inertia_y_kg_m2=excluded.inertia_y_kg_m2, inertia_z_kg_m2=excluded.inertia_z_kg_m2, "
                      "rotor_thrust_min_n=excluded.rotor_thrust_min_n, rotor_thrust_max_n=excluded.rotor_thrust_max_n, "
                      "body_rate_xy_max_rad_s=excluded.body_rate_xy_max_rad_s, "
                      "body_rate_z_max_rad_s=excluded.body_rate_z_max_rad_s, gravity_m_s2=excluded.gravity_m_s2, "
                      "alpha_xy_m=excluded.alpha_xy_m, alpha_z_m=excluded.alpha_z_m, bin_z_min_m=excluded.bin_z_min_m");
  int i = 1;
  q.bind(i++, d.name);
  for (double v : {d.mass_kg, d.arm_length_m, d.torque_constant_m, d.inertia_kg_m2.x, d.inertia_kg_m2.y,
                   d.inertia_kg_m2.z, d.rotor_thrust_min_n, d.rotor_thrust_max_n, d.body_rate_xy_max_rad_s,
                   d.body_rate_z_max_rad_s, d.gravity_m_s2, b.alpha_xy_m, b.alpha_z_m, b.z_min_m})
    q.bind(i++, v);
  q.exec();
  return model(d.name)->id;
}

std::optional<ModelRecord> PrimitiveStore::model(const std::string& name) {
  SQLite::Statement q(db_, std::string("SELECT ") + kModelColumns + " FROM drone_model WHERE name = ?");
  q.bind(1, name);
  if (!q.executeStep()) return std::nullopt;
  return readModel(q);
}

std::vector<ModelRecord> PrimitiveStore::models() {
  SQLite::Statement q(db_, std::string("SELECT ") + kModelColumns + " FROM drone_model ORDER BY id");
  std::vector<ModelRecord> out;
  while (q.executeStep()) out.push_back(readModel(q));
  return out;
}

std::int64_t PrimitiveStore::insertProcessed(const ModelRecord& m, const Primitive& p) {
  float max_speed = 0.0f;
  for (const auto& s : p.states) max_speed = std::max(max_speed, core::norm(s.velocity));
  SQLite::Statement q(db_,
                      "INSERT INTO primitive (model_id, w1_x, w1_y, w1_z, w2_x, w2_y, w2_z, w3_x, w3_y, w3_z, "
                      "duration_s, time_step_s, state_count, length_m, max_speed_m_s, states, rotor_thrusts, controls, "
                      "solver, tolerance_m, seed, compute_time_s) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  int i = 1;
  q.bind(i++, m.id);
  for (const auto& w : p.waypoints) {
    q.bind(i++, static_cast<double>(w.x));
    q.bind(i++, static_cast<double>(w.y));
    q.bind(i++, static_cast<double>(w.z));
  }
  q.bind(i++, static_cast<double>(p.duration()));
  q.bind(i++, static_cast<double>(p.time_step_s));
  q.bind(i++, static_cast<int>(p.states.size()));
  q.bind(i++, static_cast<double>(p.pathLength()));
  q.bind(i++, static_cast<double>(max_speed));
  q.bindNoCopy(i++, p.states.data(), static_cast<int>(p.states.size() * sizeof(core::State)));
  q.bindNoCopy(i++, p.rotor_thrusts.data(), static_cast<int>(p.rotor_thrusts.size() * sizeof(RotorThrusts)));
  q.bindNoCopy(i++, p.controls.data(), static_cast<int>(p.controls.size() * sizeof(core::Control)));
  q.bind(i++, p.provenance.solver);
  q.bind(i++, p.provenance.tolerance_m);
  q.bind(i++, static_cast<int64_t>(p.provenance.seed));
  q.bind(i++, p.provenance.compute_time_s);
  q.exec();
  const std::int64_t id = db_.getLastInsertRowid();
  binPrimitive(m, id, p);
  growRange(m, p);
  return id;
}

void PrimitiveStore::binPrimitive(const ModelRecord& m, std::int64_t id, const Primitive& p) {
  SQLite::Statement q(db_, "INSERT INTO primitive_bin (model_id, bin_xy, bin_z, primitive_id, state_index) VALUES (?,?,?,?,?)");
  for (size_t j = 0; j < p.states.size(); ++j) {
    const BinKey b = binOf(m.bins, p.states[j].position);  // Alg. 4
    q.bind(1, m.id);
    q.bind(2, b.xy);
    q.bind(3, b.z);
    q.bind(4, id);
    q.bind(5, static_cast<int>(j));
    q.exec();
    q.reset();
  }
}

void PrimitiveStore::growRange(const ModelRecord& m, const Primitive& p) {
  float xy = 0.0f, z_lo = 1e30f, z_hi = -1e30f;
  for (const auto& s : p.states) {
    xy = std::max(xy, std::sqrt(s.position.x * s.position.x + s.position.y * s.position.y));
    z_lo = std::min(z_lo, s.position.z);
    z_hi = std::max(z_hi, s.position.z);
  }
  SQLite::Statement q(db_,
                      "UPDATE drone_model SET range_xy_max_m = max(range_xy_max_m, ?), "
                      "range_z_min_m = min(range_z_min_m, ?), range_z_max_m = max(range_z_max_m, ?) WHERE id = ?");
  q.bind(1, static_cast<double>(xy));
  q.bind(2, static_cast<double>(z_lo));
  q.bind(3, static_cast<double>(z_hi));
  q.bind(4, m.id);
  q.exec();
}

std::int64_t PrimitiveStore::importPrimitive(RawPrimitive raw, float time_step_s) {
  std::vector<RawPrimitive> one;
  one.push_back(std::move(raw));
  return importAll(std::move(one), time_step_s).front();
}

std::int64_t PrimitiveStore::existingCopy(const ModelRecord& m, const Primitive& p) {
  // The criterion of primitive_merge.cpp's existingCopy, so that import and merge agree.
  if (p.provenance.seed != 0) {
    SQLite::Statement q(db_,
                        "SELECT id FROM primitive WHERE model_id = ? AND seed = ? AND solver = ? AND tolerance_m = ? "
                        "ORDER BY id LIMIT 1");
    q.bind(1, m.id);
    q.bind(2, static_cast<int64_t>(p.provenance.seed));
    q.bind(3, p.provenance.solver);
    q.bind(4, p.provenance.tolerance_m);
    return q.executeStep() ? q.getColumn(0).getInt64() : 0;
  }
  // duration_s first: the (model_id, duration_s) index narrows the rows whose states are compared.
  SQLite::Statement q(db_,
                      "SELECT id FROM primitive WHERE model_id = ? AND duration_s = ? AND seed = 0 AND states = ? "
                      "ORDER BY id LIMIT 1");
  q.bind(1, m.id);
  q.bind(2, static_cast<double>(p.duration()));
  q.bindNoCopy(3, p.states.data(), static_cast<int>(p.states.size() * sizeof(core::State)));
  return q.executeStep() ? q.getColumn(0).getInt64() : 0;
}

std::vector<std::int64_t> PrimitiveStore::importAll(std::vector<RawPrimitive> raws, float time_step_s,
                                                    const std::function<void(size_t, size_t)>& progress,
                                                    size_t* already_there) {
  if (already_there) *already_there = 0;
  if (!(time_step_s > 0.0f)) throw std::invalid_argument("time step must be > 0");
  std::vector<std::int64_t> ids;
  // IMMEDIATE: take the write lock up front, so that concurrent writers (generate's workers)
  // wait on the busy timeout instead of failing to upgrade a read transaction.
  SQLite::Transaction tx(db_, SQLite::TransactionBehavior::IMMEDIATE);
  std::string cached_name;
  ModelRecord m;
  core::DroneModel derived;
  for (size_t i = 0; i < raws.size(); ++i) {
    RawPrimitive& raw = raws[i];
    try {
      validateRaw(raw);
      Primitive& p = raw.primitive;
      if (p.model != cached_name) {
        const auto found = model(p.model);
        if (!found) throw std::runtime_error("unknown drone model '" + p.model + "' (add it first: mppi-db init --model)");
        m = *found;
        derived = core::makeDroneModel(m.drone);
        cached_name = p.model;
      }
      std::vector<double> times = raw.times;
      if (times.empty()) {
        if (!(p.time_step_s > 0.0f)) throw std::invalid_argument("primitive needs times or time_step_s");
        for (size_t k = 0; k < p.states.size(); ++k) times.push_back(static_cast<double>(k) * p.time_step_s);
      }
      resample(times, &p, time_step_s);
      moveToOrigin(&p);
      completeInputs(derived, &p);
      if (const std::int64_t copy = existingCopy(m, p); copy != 0) {
        ids.push_back(copy);
        if (already_there) ++*already_there;
      } else {
        ids.push_back(insertProcessed(m, p));
      }
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("primitive " + std::to_string(i) + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("primitive " + std::to_string(i) + ": " + e.what());
    }
    if (progress) progress(i + 1, raws.size());
  }
  tx.commit();
  return ids;
}

std::optional<Primitive> PrimitiveStore::get(std::int64_t id) {
  SQLite::Statement q(db_,
                      "SELECT m.name, w1_x, w1_y, w1_z, w2_x, w2_y, w2_z, w3_x, w3_y, w3_z, time_step_s, states, "
                      "rotor_thrusts, controls, solver, tolerance_m, seed, compute_time_s "
                      "FROM primitive p JOIN drone_model m ON m.id = p.model_id WHERE p.id = ?");
  q.bind(1, id);
  if (!q.executeStep()) return std::nullopt;
  Primitive p;
  p.id = id;
  p.model = q.getColumn(0).getString();
  for (int w = 0; w < 3; ++w)
    p.waypoints[w] = {static_cast<float>(q.getColumn(1 + 3 * w).getDouble()), static_cast<float>(q.getColumn(2 + 3 * w).getDouble()),
                      static_cast<float>(q.getColumn(3 + 3 * w).getDouble())};
  p.time_step_s = static_cast<float>(q.getColumn(10).getDouble());
  decodeSamples(q.getColumn(11).getBlob(), q.getColumn(11).getBytes(), q.getColumn(12).getBlob(), q.getColumn(12).getBytes(),
                q.getColumn(13).getBlob(), q.getColumn(13).getBytes(), &p);
  p.provenance = {q.getColumn(14).getString(), q.getColumn(15).getDouble(), q.getColumn(16).getInt64(),
                  q.getColumn(17).getDouble()};
  return p;
}

std::vector<PrimitiveSummary> PrimitiveStore::list(const ListFilter& f) {
  SQLite::Statement q(db_,
                      "SELECT p.id, m.name, p.duration_s, p.length_m, p.state_count FROM primitive p "
                      "JOIN drone_model m ON m.id = p.model_id WHERE (?1 = '' OR m.name = ?1) AND p.id > ?2 "
                      "AND p.duration_s BETWEEN ?3 AND ?4 AND p.length_m BETWEEN ?5 AND ?6 ORDER BY p.id LIMIT ?7");
  q.bind(1, f.model);
  q.bind(2, f.after_id);
  q.bind(3, static_cast<double>(f.min_duration_s));
  q.bind(4, static_cast<double>(f.max_duration_s));
  q.bind(5, static_cast<double>(f.min_length_m));
  q.bind(6, static_cast<double>(f.max_length_m));
  q.bind(7, f.limit);
  std::vector<PrimitiveSummary> out;
  while (q.executeStep())
    out.push_back({q.getColumn(0).getInt64(), q.getColumn(1).getString(), static_cast<float>(q.getColumn(2).getDouble()),
                   static_cast<float>(q.getColumn(3).getDouble()), q.getColumn(4).getInt()});
  return out;
}

std::vector<std::int64_t> PrimitiveStore::ids(const std::string& model_name) {
  SQLite::Statement q(db_, "SELECT p.id FROM primitive p JOIN drone_model m ON m.id = p.model_id WHERE m.name = ? ORDER BY p.id");
  q.bind(1, model_name);
  std::vector<std::int64_t> out;
  while (q.executeStep()) out.push_back(q.getColumn(0).getInt64());
  return out;
}

bool PrimitiveStore::remove(std::int64_t id) {
  SQLite::Statement q(db_, "DELETE FROM primitive WHERE id = ?");  // bins follow by ON DELETE CASCADE
  q.bind(1, id);
  return q.exec() > 0;
}

void PrimitiveStore::reindex(const std::string& model_name, const std::function<void(size_t, size_t)>& progress) {
  const auto m = model(model_name);
  if (!m) throw std::runtime_error("unknown drone model '" + model_name + "'");
  const auto all = ids(model_name);
  SQLite::Transaction tx(db_);
  SQLite::Statement clear(db_, "DELETE FROM primitive_bin WHERE model_id = ?");
  clear.bind(1, m->id);
  clear.exec();
  SQLite::Statement range(db_, "UPDATE drone_model SET range_xy_max_m = 0, range_z_min_m = 0, range_z_max_m = 0 WHERE id = ?");
  range.bind(1, m->id);
  range.exec();
  for (size_t i = 0; i < all.size(); ++i) {
    const auto p = get(all[i]);
    binPrimitive(*m, all[i], *p);
    growRange(*m, *p);
    if (progress) progress(i + 1, all.size());
  }
  tx.commit();
}

StoreStats PrimitiveStore::stats(const std::string& model_name) {
  const auto m = model(model_name);
  if (!m) throw std::runtime_error("unknown drone model '" + model_name + "'");
  StoreStats s;
  s.model = model_name;
  s.bins = m->bins;
  s.range_xy_max_m = m->range_xy_max_m;
  s.range_z_min_m = m->range_z_min_m;
  s.range_z_max_m = m->range_z_max_m;
  SQLite::Statement a(db_, "SELECT count(*), coalesce(sum(state_count), 0) FROM primitive WHERE model_id = ?");
  a.bind(1, m->id);
  a.executeStep();
  s.primitives = a.getColumn(0).getInt64();
  s.states = a.getColumn(1).getInt64();
  SQLite::Statement b(db_, "SELECT count(*), (SELECT count(*) FROM (SELECT DISTINCT bin_xy, bin_z FROM primitive_bin WHERE model_id = ?1)) FROM primitive_bin WHERE model_id = ?1");
  b.bind(1, m->id);
  b.executeStep();
  s.bin_rows = b.getColumn(0).getInt64();
  s.bins_filled = b.getColumn(1).getInt64();
  return s;
}

std::vector<std::string> PrimitiveStore::check() {
  std::vector<std::string> problems;
  SQLite::Statement integrity(db_, "PRAGMA integrity_check");
  while (integrity.executeStep()) {
    const std::string r = integrity.getColumn(0).getString();
    if (r != "ok") problems.push_back("integrity: " + r);
  }
  // One line per table and missing parent (primitive_bin has no rowid to name each row by).
  SQLite::Statement fk(db_, "SELECT \"table\", parent, count(*) FROM pragma_foreign_key_check GROUP BY 1, 2");
  // A version 2 file (no delete triggers) gets them from a sqlite3 shell's DELETE; migrating drops them.
  const bool before_triggers = db_.execAndGet("PRAGMA user_version").getInt() < 3;
  while (fk.executeStep())
    problems.push_back("foreign key: " + fk.getColumn(2).getString() + " rows of " + fk.getColumn(0).getString() +
                       " refer to a " + fk.getColumn(1).getString() + " that does not exist" +
                       (before_triggers ? " (`mppi-db init` migrates the file, which drops them)" : ""));
  SQLite::Statement counts(db_,
                           "SELECT p.id, p.state_count, (SELECT count(*) FROM primitive_bin b WHERE b.primitive_id = p.id) "
                           "FROM primitive p");
  while (counts.executeStep())
    if (counts.getColumn(1).getInt() != counts.getColumn(2).getInt())
      problems.push_back("primitive " + counts.getColumn(0).getString() + ": " + counts.getColumn(2).getString() + " bin rows for " +
                         counts.getColumn(1).getString() + " states (run mppi-db reindex)");
  checkSamplesAndBins(problems);
  return problems;
}

void PrimitiveStore::checkSamplesAndBins(std::vector<std::string>& problems) {
  // What the server refuses a file for (a sample no drone can fly: the live index will not load
  // it) and what Alg. 6 would answer wrongly from (a state in another bin than Alg. 4 puts it,
  // after SQL edited either): the counts above do not see them.
  std::map<std::int64_t, BinParams> bins;
  for (const ModelRecord& m : models()) bins[m.id] = m.bins;
  SQLite::Statement rows(db_, "SELECT id, model_id, states, rotor_thrusts, controls FROM primitive ORDER BY id");
  SQLite::Statement binned(db_,
                           "SELECT state_index, bin_xy, bin_z, model_id FROM primitive_bin WHERE primitive_id = ? "
                           "ORDER BY state_index");
  while (rows.executeStep()) {
    const std::string id = rows.getColumn(0).getString();
    Primitive p;
    try {
      decodeSamples(rows.getColumn(2).getBlob(), rows.getColumn(2).getBytes(), rows.getColumn(3).getBlob(),
                    rows.getColumn(3).getBytes(), rows.getColumn(4).getBlob(), rows.getColumn(4).getBytes(), &p);
    } catch (const std::exception& e) {
      problems.push_back("primitive " + id + ": " + e.what());
      continue;
    }
    if (const std::string bad = implausibleSamples(p); !bad.empty()) {
      problems.push_back("primitive " + id + " is not flyable: " + bad +
                         " (a server refuses the file while it holds it)");
      continue;
    }
    const auto model = bins.find(rows.getColumn(1).getInt64());
    if (model == bins.end()) continue;  // named by the foreign key check
    binned.bind(1, rows.getColumn(0).getInt64());
    int misplaced = 0, first = -1, expected_index = 0;
    bool indices_ok = true;
    while (binned.executeStep()) {
      const int j = binned.getColumn(0).getInt();
      indices_ok = indices_ok && j == expected_index++;
      const BinKey want =
          j >= 0 && j < static_cast<int>(p.states.size()) ? binOf(model->second, p.states[j].position) : BinKey{-1, -1};
      if (want.xy < 0 || binned.getColumn(1).getInt() != want.xy || binned.getColumn(2).getInt() != want.z ||
          binned.getColumn(3).getInt64() != model->first) {
        if (first < 0) first = j;
        ++misplaced;
      }
    }
    binned.reset();
    if (!indices_ok || misplaced > 0)
      problems.push_back("primitive " + id + ": " +
                         (indices_ok ? std::to_string(misplaced) +
                                           " bin rows not where Alg. 4 puts their state (first: state " +
                                           std::to_string(first) + ")"
                                     : std::string("its bin rows do not number its states 0, 1, 2, ...")) +
                         " (run mppi-db reindex)");
  }
}

}  // namespace mppi::db
