#include "primitive_index.hpp"

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>

#include <cmath>
#include <stdexcept>

#include "primitive_store.hpp"
#include "schema.hpp"

namespace mppi::db {
namespace {

core::Vec3 rotateZ(core::Vec3 v, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}

/// Distance in the (horizontal radius, height) half-plane: the distance after the best yaw, the
/// invariant of the cylindrical bins (Alg. 5 "closest in R^3" taken up to the rotation Alg. 6 applies).
float cylindricalDistance(core::Vec3 a, core::Vec3 b) {
  const float dr = std::hypot(a.x, a.y) - std::hypot(b.x, b.y);
  const float dz = a.z - b.z;
  return std::sqrt(dr * dr + dz * dz);
}

QueryResult linearInterpolation(core::Vec3 w1, core::Vec3 w2, core::Vec3 w3, float speed, float step) {
  QueryResult r;
  r.source = QuerySource::kLinearInterpolation;
  r.time_step_s = step;
  const core::Vec3 pts[3] = {w1, w2, w3};
  for (int seg = 0; seg < 2; ++seg) {
    const core::Vec3 d = pts[seg + 1] - pts[seg];
    const float len = core::norm(d);
    const int n = std::max(1, static_cast<int>(std::ceil(len / (speed * step))));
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
    case QuerySource::kBin: return "bin";
    case QuerySource::kNeighbourBin: return "neighbour_bin";
    default: return "linear_interpolation";
  }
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
  SQLite::Statement rows(db,
                         "SELECT id, model_id, time_step_s, states, rotor_thrusts, controls, w1_x, w1_y, w1_z, w2_x, w2_y, w2_z, "
                         "w3_x, w3_y, w3_z FROM primitive ORDER BY id");
  while (rows.executeStep()) {
    auto& m = index->models_[names.at(rows.getColumn(1).getInt64())];
    Primitive p;
    p.id = rows.getColumn(0).getInt64();
    p.time_step_s = static_cast<float>(rows.getColumn(2).getDouble());
    decodeSamples(rows.getColumn(3).getBlob(), rows.getColumn(3).getBytes(), rows.getColumn(4).getBlob(),
                  rows.getColumn(4).getBytes(), rows.getColumn(5).getBlob(), rows.getColumn(5).getBytes(), &p);
    for (int w = 0; w < 3; ++w)
      p.waypoints[w] = {static_cast<float>(rows.getColumn(6 + 3 * w).getDouble()),
                        static_cast<float>(rows.getColumn(7 + 3 * w).getDouble()),
                        static_cast<float>(rows.getColumn(8 + 3 * w).getDouble())};
    m.time_step_s = p.time_step_s;
    const int pi = static_cast<int>(m.primitives.size());
    // The cells are rebuilt from the states with the model's resolutions (Alg. 4), the same
    // rule that fills the primitive_bin table.
    for (int j = 0; j < static_cast<int>(p.states.size()); ++j)
      m.cells[key(binOf(m.bins, p.states[j].position))].push_back({pi, j});
    m.primitives.push_back(std::move(p));
  }
  tx.commit();
  return index;
}

size_t PrimitiveIndex::primitives(const std::string& model) const {
  const auto it = models_.find(model);
  return it == models_.end() ? 0 : it->second.primitives.size();
}

QueryResult PrimitiveIndex::query(const std::string& model, core::Vec3 w1, core::Vec3 w2, core::Vec3 w3,
                                  float fallback_speed_m_s) const {
  const auto it = models_.find(model);
  if (it == models_.end()) throw std::out_of_range("unknown drone model '" + model + "'");
  const ModelIndex& m = it->second;
  const core::Vec3 w2t = w2 - w1;  // Alg. 6 line 1
  const BinKey center = binOf(m.bins, w2t);

  // Alg. 5: per primitive in the cell, its state nearest to w2t (up to yaw).
  std::vector<Entry> unique;
  std::vector<float> unique_distance;
  std::unordered_map<int, size_t> slot;  // primitive -> its place in `unique`
  auto gather = [&](BinKey b) {
    const auto cell = m.cells.find(key(b));
    if (cell == m.cells.end()) return;
    for (const Entry& e : cell->second) {
      const float d = cylindricalDistance(m.primitives[e.primitive].states[e.state].position, w2t);
      const auto [found, inserted] = slot.emplace(e.primitive, unique.size());
      if (inserted) {
        unique.push_back(e);
        unique_distance.push_back(d);
      } else if (d < unique_distance[found->second]) {
        unique[found->second].state = e.state;
        unique_distance[found->second] = d;
      }
    }
  };
  QuerySource source = QuerySource::kBin;
  gather(center);
  if (unique.empty()) {  // the thesis fell back at once; the neighbours usually hold a close fit
    source = QuerySource::kNeighbourBin;
    for (int dxy = -1; dxy <= 1; ++dxy)
      for (int dz = -1; dz <= 1; ++dz)
        if (dxy != 0 || dz != 0) gather({center.xy + dxy, center.z + dz});
  }

  // Alg. 6 lines 6-19: rotate each candidate so it passes w2, keep the one closest to w3 after.
  const float phi_w = std::atan2(w2t.y, w2t.x);
  float best = INFINITY, best_delta = 0.0f;
  int best_p = -1, best_j2 = 0, best_j3 = 0;
  for (const Entry& e : unique) {
    const Primitive& p = m.primitives[e.primitive];
    const core::Vec3 s = p.states[e.state].position;
    const float delta = std::atan2(s.y, s.x) - phi_w;
    const core::Vec3 w3t = rotateZ(w3 - w1, delta);
    for (int j = e.state + 1; j < static_cast<int>(p.states.size()); ++j) {  // only after w2 (lines 13-14)
      const float d = core::squaredNorm(p.states[j].position - w3t);
      if (d < best) {
        best = d;
        best_delta = delta;
        best_p = e.primitive;
        best_j2 = e.state;
        best_j3 = j;
      }
    }
  }
  if (best_p < 0) return linearInterpolation(w1, w2, w3, fallback_speed_m_s, m.time_step_s);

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

LivePrimitiveIndex::LivePrimitiveIndex(const std::string& path, std::chrono::milliseconds poll)
    : db_(std::make_unique<SQLite::Database>(openPrimitiveDatabase(path, OpenMode::kReadOnly))) {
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

void LivePrimitiveIndex::refresh() {
  std::lock_guard<std::mutex> lock(refresh_mutex_);
  const std::int64_t version = db_->execAndGet("PRAGMA data_version").getInt64();
  if (version == seen_version_ && current_) return;
  auto fresh = PrimitiveIndex::load(*db_);
  seen_version_ = version;
  std::atomic_store(&current_, fresh);
  reloads_.fetch_add(1);
}

void LivePrimitiveIndex::pollLoop(std::chrono::milliseconds poll) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  while (!stop_cv_.wait_for(lock, poll, [this] { return stopping_; })) {
    lock.unlock();
    try {
      refresh();
    } catch (const std::exception&) {
      // A writer holding the file past the busy timeout: keep serving the last snapshot.
    }
    lock.lock();
  }
}

}  // namespace mppi::db
