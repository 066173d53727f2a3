#include "db/primitive_index.hpp"

#include "core/state_bounds.hpp"

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "db/primitive_store.hpp"
#include "db/schema.hpp"

namespace mppi::db {
namespace {

/// A candidate that passes w2 and w3 within these is taken to be made for the triplet (mppi-db
/// seed at its 0.05 m tolerance: w2 within 0.1 m, w3 within 0.25 m after the cut at w1 and the
/// 0.01 s samples at speed).
constexpr float kExactW2M = 0.15f;
constexpr float kExactW3M = 0.3f;

core::Vec3 rotateZ(core::Vec3 v, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}

QueryResult linearInterpolation(core::Vec3 w1, core::Vec3 w2, core::Vec3 w3, float speed, float step) {
  QueryResult r;
  r.source = QuerySource::kLinearInterpolation;
  r.time_step_s = step;
  const core::Vec3 pts[3] = {w1, w2, w3};
  for (int seg = 0; seg < 2; ++seg) {
    const core::Vec3 d = pts[seg + 1] - pts[seg];
    const float len = core::norm(d);
    // In double and capped: a speed or step near zero must not make the count infinite (UB).
    const double samples =
        std::ceil(static_cast<double>(len) / (static_cast<double>(speed) * static_cast<double>(step)));
    const int n = std::isfinite(samples) ? static_cast<int>(std::clamp(samples, 1.0, 1e6)) : 1;
    const core::Vec3 v = len > 0.0f ? (speed / len) * d : core::Vec3{};
    for (int i = 0; i < n; ++i) {
      core::State s;
      s.position = pts[seg] + (static_cast<float>(i) / static_cast<float>(n)) * d;
      s.velocity = v;
      r.states.push_back(s);
    }
    if (seg == 0) r.w2_index = static_cast<int>(r.states.size());
  }
  core::State end;
  end.position = w3;
  r.states.push_back(end);
  r.w3_index = static_cast<int>(r.states.size()) - 1;
  r.controls.assign(r.states.size(), core::Control{});  // no input guess: the caller keeps its own
  return r;
}

}  // namespace

const char* toString(QuerySource s) {
  switch (s) {
    case QuerySource::kBin:
      return "bin";
    case QuerySource::kNeighbourBin:
      return "neighbour_bin";
    default:
      return "linear_interpolation";
  }
}

const CourseFlight* PrimitiveIndex::courseFlight(const std::string& model, const std::string& course,
                                                 double max_tolerance_m) const {
  const CourseFlight* best = nullptr;
  for (const CourseFlight& f : course_flights_)
    if (f.model == model && f.course == course && f.tolerance_m <= max_tolerance_m &&
        (best == nullptr || f.tolerance_m > best->tolerance_m))
      best = &f;
  return best;
}

std::shared_ptr<const PrimitiveIndex> PrimitiveIndex::load(SQLite::Database& db) {
  auto index = std::make_shared<PrimitiveIndex>();
  SQLite::Transaction tx(db, SQLite::TransactionBehavior::DEFERRED);  // one consistent snapshot
  index->data_version_ = db.execAndGet("PRAGMA data_version").getInt64();
  std::unordered_map<std::int64_t, std::string> names;
  SQLite::Statement models(db, "SELECT id, name, alpha_xy_m, alpha_z_m, bin_z_min_m FROM drone_model");
  while (models.executeStep()) {
    names[models.getColumn(0).getInt64()] = models.getColumn(1).getString();
    auto& m = index->models_[models.getColumn(1).getString()];
    m.bins = {static_cast<float>(models.getColumn(2).getDouble()), static_cast<float>(models.getColumn(3).getDouble()),
              static_cast<float>(models.getColumn(4).getDouble())};
  }
  index->course_flights_ = loadCourseFlights(db);
  SQLite::Statement rows(
      db,
      "SELECT id, model_id, time_step_s, states, rotor_thrusts, controls, w1_x, w1_y, w1_z, w2_x, w2_y, w2_z, "
      "w3_x, w3_y, w3_z FROM primitive ORDER BY id");
  while (rows.executeStep()) {
    auto& m = index->models_[names.at(rows.getColumn(1).getInt64())];
    Primitive p;
    p.id = rows.getColumn(0).getInt64();
    p.time_step_s = static_cast<float>(rows.getColumn(2).getDouble());
    decodeSamples(rows.getColumn(3).getBlob(), rows.getColumn(3).getBytes(), rows.getColumn(4).getBlob(),
                  rows.getColumn(4).getBytes(), rows.getColumn(5).getBlob(), rows.getColumn(5).getBytes(), &p);
    // A row written with SQL skipped the import's checks; a non-finite or absurd sample must
    // never become a controller's reference (NaN costs end a session mid-flight). Like a torn
    // row, it fails the load: the last good snapshot keeps serving and the error names the row.
    const std::string implausible = implausibleSamples(p);
    if (!implausible.empty())
      throw std::runtime_error("primitive " + std::to_string(p.id) + " is not flyable: " + implausible);
    for (int w = 0; w < 3; ++w)
      p.waypoints[w] = {static_cast<float>(rows.getColumn(6 + 3 * w).getDouble()),
                        static_cast<float>(rows.getColumn(7 + 3 * w).getDouble()),
                        static_cast<float>(rows.getColumn(8 + 3 * w).getDouble())};
    m.time_step_s = p.time_step_s;
    const int pi = static_cast<int>(m.primitives.size());
    // The cells are rebuilt from the states with the model's resolutions (Alg. 4), the same
    // rule that fills the primitive_bin table, as runs of consecutive states.
    Positions pos;
    std::int64_t run_key = 0;
    for (int j = 0; j < static_cast<int>(p.states.size()); ++j) {
      const core::Vec3 x = p.states[j].position;
      pos.x.push_back(x.x);
      pos.y.push_back(x.y);
      pos.z.push_back(x.z);
      const std::int64_t k = key(binOf(m.bins, x));
      auto& runs = m.cells[k];
      if (j > 0 && k == run_key && !runs.empty() && runs.back().primitive == pi && runs.back().last == j - 1)
        runs.back().last = j;
      else
        runs.push_back({pi, j, j});
      run_key = k;
    }
    m.positions.push_back(std::move(pos));
    m.primitives.push_back(std::move(p));
  }
  tx.commit();
  return index;
}

size_t PrimitiveIndex::primitives(const std::string& model) const {
  const auto it = models_.find(model);
  return it == models_.end() ? 0 : it->second.primitives.size();
}

std::string tripletProblem(core::Vec3 w1, core::Vec3 w2, core::Vec3 w3) {
  for (const core::Vec3& w : {w1, w2, w3})
    for (const float c : {w.x, w.y, w.z})
      if (!std::isfinite(c) || std::abs(c) > core::kMaxAbsPositionM)
        return "w1, w2, w3 must be finite with coordinates within +-" +
               std::to_string(static_cast<int>(core::kMaxAbsPositionM)) + " m";
  const double leg12 = core::norm(w2 - w1), leg23 = core::norm(w3 - w2);
  if (leg12 > kMaxTripletLegM || leg23 > kMaxTripletLegM) return "consecutive waypoints at most 100 m apart";
  if (leg12 < kMinTripletLegM || leg23 < kMinTripletLegM) return "consecutive waypoints at least 0.2 m apart";
  return "";
}

QueryResult PrimitiveIndex::query(const std::string& model, core::Vec3 w1, core::Vec3 w2, core::Vec3 w3,
                                  float fallback_speed_m_s) const {
  return search(model, w1, w2, w3, fallback_speed_m_s);
}

QueryResult PrimitiveIndex::queryPrimitiveOnly(const std::string& model, core::Vec3 w1, core::Vec3 w2,
                                               core::Vec3 w3) const {
  return search(model, w1, w2, w3, std::nullopt);
}

QueryResult PrimitiveIndex::search(const std::string& model, core::Vec3 w1, core::Vec3 w2, core::Vec3 w3,
                                   std::optional<float> fallback_speed_m_s) const {
  const auto it = models_.find(model);
  if (it == models_.end()) {
    std::string known;
    for (const auto& [name, index] : models_) known += (known.empty() ? "" : ", ") + name;
    throw std::out_of_range("unknown drone model '" + model + "' (the index holds " +
                            (known.empty() ? std::string("none") : known) + ")");
  }
  const ModelIndex& m = it->second;
  const core::Vec3 w2t = w2 - w1;  // Alg. 6 line 1
  const BinKey center = binOf(m.bins, w2t);

  // Alg. 5: the candidates are the runs of states in the cell, each entered at its state
  // nearest to w2t (up to yaw); a primitive with two runs is simply tried twice.
  const float w2_r = std::sqrt(w2t.x * w2t.x + w2t.y * w2t.y);
  float best = INFINITY, best_delta = 0.0f;
  int best_p = -1, best_j2 = 0, best_j3 = 0;
  // A candidate counts only where it passes w2 within sqrt(max_w2_sq) and w3 within sqrt(max_w3_sq).
  auto tryCell = [&](BinKey b, float max_w2_sq, float max_w3_sq) {
    const auto cell = m.cells.find(key(b));
    if (cell == m.cells.end()) return false;
    for (const Run& run : cell->second) {
      const Positions& pos = m.positions[run.primitive];
      int j2 = run.first;
      float d2 = INFINITY;
      for (int j = run.first; j <= run.last; ++j) {
        const float dr = std::sqrt(pos.x[j] * pos.x[j] + pos.y[j] * pos.y[j]) - w2_r;
        const float dz = pos.z[j] - w2t.z;
        if (dr * dr + dz * dz < d2) {
          d2 = dr * dr + dz * dz;
          j2 = j;
        }
      }
      if (d2 > max_w2_sq) continue;
      // Alg. 6 lines 9-12: the yaw delta that puts this state on w2's bearing, and w3 in the
      // primitive's frame; cos and sin of delta come from the two bearings without trigonometry.
      const float sx = pos.x[j2], sy = pos.y[j2];
      const float norm = std::sqrt((sx * sx + sy * sy) * (w2_r * w2_r));
      const float c = norm > 0.0f ? (sx * w2t.x + sy * w2t.y) / norm : 1.0f;
      const float sn = norm > 0.0f ? (sy * w2t.x - sx * w2t.y) / norm : 0.0f;
      const core::Vec3 w13 = w3 - w1;
      const core::Vec3 w3t{c * w13.x - sn * w13.y, sn * w13.x + c * w13.y, w13.z};
      // Lines 12-14: the closest state after j2 only (a w3 reached before w2 does not count).
      // Two passes: a vectorized minimum, then the index only for the rare improvement.
      const int n = static_cast<int>(pos.x.size());
      const float* xs = pos.x.data();
      const float* ys = pos.y.data();
      const float* zs = pos.z.data();
      float local = INFINITY;
#pragma omp simd reduction(min : local)
      for (int j = j2 + 1; j < n; ++j) {
        const float dx = xs[j] - w3t.x, dy = ys[j] - w3t.y, dz = zs[j] - w3t.z;
        local = std::min(local, dx * dx + dy * dy + dz * dz);
      }
      if (local < best && local <= max_w3_sq) {
        const float delta = std::atan2(sn, c);
        int j3 = j2 + 1;
        for (int j = j2 + 1; j < n; ++j) {
          const float dx = xs[j] - w3t.x, dy = ys[j] - w3t.y, dz = zs[j] - w3t.z;
          if (dx * dx + dy * dy + dz * dz == local) {
            j3 = j;
            break;
          }
        }
        best = local;
        best_delta = delta;
        best_p = run.primitive;
        best_j2 = j2;
        best_j3 = j3;
      }
    }
    return !cell->second.empty();
  };
  // The neighbours of the centre cell within [xy_lo, xy_hi] x [z_lo, z_hi] of it.
  auto tryNeighbours = [&](int xy_lo, int xy_hi, int z_lo, int z_hi, float max_w2_sq, float max_w3_sq) {
    for (int dxy = xy_lo; dxy <= xy_hi; ++dxy)
      for (int dz = z_lo; dz <= z_hi; ++dz)
        if (dxy != 0 || dz != 0) tryCell({center.xy + dxy, center.z + dz}, max_w2_sq, max_w3_sq);
  };
  QuerySource source = QuerySource::kBin;
  if (!tryCell(center, INFINITY, INFINITY)) {  // the thesis fell back at once; the neighbours usually hold a close fit
    source = QuerySource::kNeighbourBin;
    tryNeighbours(-1, 1, -1, 1, INFINITY, INFINITY);
  } else if (best > kExactW3M * kExactW3M) {
    // A primitive made for this very triplet (mppi-db seed) has its state at w2 in a neighbour
    // cell whenever w2 - w1 lies within its tolerance of a cell boundary - flat courses sit on
    // one (dz = 0). Such an exact fit beats the centre's best; an inexact neighbour does not (a
    // wider search by w3 alone made the shipped laps slower: docs/primitive-reference.md). Only
    // the cells within kExactW2M of w2 can hold one.
    const float r_in = w2_r - static_cast<float>(center.xy) * m.bins.alpha_xy_m;
    const float z_in = w2t.z - m.bins.z_min_m - static_cast<float>(center.z) * m.bins.alpha_z_m;
    const int xy_lo = r_in < kExactW2M ? -1 : 0, xy_hi = m.bins.alpha_xy_m - r_in < kExactW2M ? 1 : 0;
    const int z_lo = z_in < kExactW2M ? -1 : 0, z_hi = m.bins.alpha_z_m - z_in < kExactW2M ? 1 : 0;
    const int centre_best = best_p;
    tryNeighbours(xy_lo, xy_hi, z_lo, z_hi, kExactW2M * kExactW2M, kExactW3M * kExactW3M);
    if (best_p != centre_best) source = QuerySource::kNeighbourBin;
  }
  if (best_p < 0) {
    if (fallback_speed_m_s) return linearInterpolation(w1, w2, w3, *fallback_speed_m_s, m.time_step_s);
    QueryResult none;
    none.source = QuerySource::kLinearInterpolation;
    return none;
  }

  // Line 22: rotate by -delta about z and move to w1.
  const Primitive& p = m.primitives[best_p];
  QueryResult r;
  r.source = source;
  r.primitive_id = p.id;
  r.rotation_rad = -best_delta;
  r.w3_distance_m = std::sqrt(best);
  r.w2_index = best_j2;
  r.w3_index = best_j3;
  r.time_step_s = p.time_step_s;
  r.states.reserve(p.states.size());
  const core::Quat yaw = core::yawQuat(-best_delta);
  for (const auto& s : p.states) {
    core::State t;
    t.position = rotateZ(s.position, -best_delta) + w1;
    t.velocity = rotateZ(s.velocity, -best_delta);
    t.orientation = core::multiply(yaw, s.orientation);
    t.body_rate = s.body_rate;  // body frame: unchanged by a yaw of the world
    r.states.push_back(t);
  }
  r.controls = p.controls;
  r.rotor_thrusts = p.rotor_thrusts;
  return r;
}

FileIdentity fileIdentityOf(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  return {true, static_cast<std::uint64_t>(st.st_ino), static_cast<std::uint64_t>(st.st_dev)};
}

LivePrimitiveIndex::LivePrimitiveIndex(const std::string& path, std::chrono::milliseconds poll,
                                       std::function<void(const std::string&)> on_error)
    : path_(path), on_error_(std::move(on_error)) {
  opened_ = fileIdentityOf(path_);
  db_ = std::make_unique<SQLite::Database>(openPrimitiveDatabase(path_, OpenMode::kReadOnly));
  refresh();
  poller_ = std::thread([this, poll] { pollLoop(poll); });
}

LivePrimitiveIndex::~LivePrimitiveIndex() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  poller_.join();
}

std::string LivePrimitiveIndex::lastError() const {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return last_error_;
}

void LivePrimitiveIndex::reopenIfReplaced() {
  const FileIdentity now = fileIdentityOf(path_);
  if (!now.exists)
    throw std::runtime_error("primitive database " + path_ + ": the file is gone (serving the last snapshot)");
  if (now == opened_) return;
  // Open the new file first: if it is no primitive database, the old connection stays.
  auto fresh = std::make_unique<SQLite::Database>(openPrimitiveDatabase(path_, OpenMode::kReadOnly));
  db_ = std::move(fresh);
  opened_ = now;
  seen_version_ = -1;  // data_version is per connection: load the new file whatever it says
  reopens_.fetch_add(1);
}

void LivePrimitiveIndex::refresh() {
  std::lock_guard<std::mutex> lock(refresh_mutex_);
  try {
    reopenIfReplaced();
    const std::int64_t version = db_->execAndGet("PRAGMA data_version").getInt64();
    if (version != seen_version_ || !current_) {
      auto fresh = PrimitiveIndex::load(*db_);
      seen_version_ = version;
      std::atomic_store(&current_, fresh);
      reloads_.fetch_add(1);
    }
  } catch (const std::exception& e) {
    errors_.fetch_add(1);
    std::lock_guard<std::mutex> error_lock(error_mutex_);
    last_error_ = e.what();
    throw;
  }
  std::lock_guard<std::mutex> error_lock(error_mutex_);
  last_error_.clear();
}

void LivePrimitiveIndex::pollLoop(std::chrono::milliseconds poll) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  std::string reported;  // the error on_error_ last heard
  while (!stop_cv_.wait_for(lock, poll, [this] { return stopping_; })) {
    lock.unlock();
    try {
      refresh();
    } catch (const std::exception&) {
      // A writer holding the file past the busy timeout, a file gone or corrupt: the last
      // snapshot keeps serving; lastError() says why (GetPrimitiveStats' index_error).
    }
    const std::string now = lastError();
    if (now != reported && on_error_) on_error_(now);
    reported = now;
    lock.lock();
  }
}

}  // namespace mppi::db
