#pragma once
// Primitives for database tests and benchmarks until the time-optimal generator exists: a smooth
// Catmull-Rom flight start -> w1 -> w2 -> w3 at a set speed, cut at w1 as in Alg. 3, with
// attitude from the acceleration (thrust along a + g, yaw 0), rates from the attitude change and
// inputs from the flat outputs. Kinematically consistent, not time-optimal.
#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/drone_model.hpp"
#include "db/primitive_store.hpp"

namespace mppi::test {

inline core::Vec3 catmullRom(core::Vec3 p0, core::Vec3 p1, core::Vec3 p2, core::Vec3 p3, float t) {
  const float t2 = t * t, t3 = t2 * t;
  return 0.5f * ((2.0f * p1) + t * (p2 - p0) + t2 * (2.0f * p0 - 5.0f * p1 + 4.0f * p2 - p3) +
                 t3 * (3.0f * p1 - p0 - 3.0f * p2 + p3));
}

/// Waypoints as in thesis Fig. 4.2: each a uniform direction at a distance in [3, 6] m.
inline std::array<core::Vec3, 4> randomTrack(std::mt19937& rng) {
  std::normal_distribution<float> n;
  std::uniform_real_distribution<float> r(3.0f, 6.0f);
  std::array<core::Vec3, 4> pts{};
  for (int i = 1; i < 4; ++i) {
    const core::Vec3 d{n(rng), n(rng), n(rng)};
    pts[i] = pts[i - 1] + (r(rng) / core::norm(d)) * d;
  }
  return pts;
}

/// A raw primitive through start (pts[0]) -> w1 -> w2 -> w3, sampled every `dt`, cut at w1.
inline db::RawPrimitive syntheticPrimitive(const std::array<core::Vec3, 4>& pts, const core::DroneModel& m,
                                           const std::string& model, float speed = 5.0f, float dt = 0.02f) {
  const core::Vec3 ext0 = pts[0] - (pts[1] - pts[0]), ext4 = pts[3] + (pts[3] - pts[2]);
  const core::Vec3 ctrl[6] = {ext0, pts[0], pts[1], pts[2], pts[3], ext4};
  std::vector<core::Vec3> pos;
  for (int seg = 0; seg < 3; ++seg) {
    const float len = core::norm(ctrl[seg + 2] - ctrl[seg + 1]);
    const int steps = std::max(2, static_cast<int>(len / (speed * dt)));
    for (int i = 0; i < steps; ++i)
      pos.push_back(catmullRom(ctrl[seg], ctrl[seg + 1], ctrl[seg + 2], ctrl[seg + 3],
                               static_cast<float>(i) / static_cast<float>(steps)));
  }
  pos.push_back(pts[3]);
  // Alg. 3 line 4: the state closest to w1.
  size_t cut = 0;
  for (size_t i = 0; i < pos.size(); ++i)
    if (core::norm(pos[i] - pts[1]) < core::norm(pos[cut] - pts[1])) cut = i;
  db::RawPrimitive raw;
  db::Primitive& p = raw.primitive;
  p.model = model;
  p.waypoints = {pts[1], pts[2], pts[3]};
  p.time_step_s = dt;
  p.provenance.solver = "synthetic-catmull-rom";
  const size_t n = pos.size();
  std::vector<core::Vec3> vel(n), acc(n);
  for (size_t i = 0; i < n; ++i) vel[i] = (1.0f / dt) * (pos[std::min(i + 1, n - 1)] - pos[i > 0 ? i - 1 : 0]);
  for (size_t i = 0; i < n; ++i) {
    const float span = (i > 0 && i + 1 < n) ? 2.0f : 1.0f;
    vel[i] = (1.0f / span) * vel[i];
  }
  for (size_t i = 0; i < n; ++i) acc[i] = (0.5f / dt) * (vel[std::min(i + 1, n - 1)] - vel[i > 0 ? i - 1 : 0]);
  std::vector<core::State> states(n);
  for (size_t i = 0; i < n; ++i) {
    const core::Vec3 thrust_dir = acc[i] + core::Vec3{0.0f, 0.0f, m.gravity};
    const core::Vec3 z = (1.0f / core::norm(thrust_dir)) * thrust_dir;
    // Shortest rotation from e_z to z: q = (1 + z_z, -z_y, z_x, 0) normalized.
    states[i].position = pos[i];
    states[i].velocity = vel[i];
    states[i].orientation = core::normalized(core::Quat{1.0f + z.z, -z.y, z.x, 0.0f});
  }
  for (size_t i = 0; i + 1 < n; ++i) {  // body rate: q_i^-1 q_{i+1} = (1, w dt / 2)
    const core::Quat a = states[i].orientation, b = states[i + 1].orientation;
    const core::Quat conj{a.w, -a.x, -a.y, -a.z};
    const core::Quat d = core::multiply(conj, b);
    states[i].body_rate = (2.0f / dt) * core::Vec3{d.x, d.y, d.z};
  }
  for (size_t i = cut; i < n; ++i) {
    p.states.push_back(states[i]);
    const core::Vec3 thrust_dir = acc[i] + core::Vec3{0.0f, 0.0f, m.gravity};
    p.controls.push_back(
        core::clampToLimits(m, {m.mass * core::norm(thrust_dir), states[std::min(i + 1, n - 1)].body_rate}));
  }
  return raw;
}

/// A new database at `path` with the thesis-sim model and `count` synthetic primitives of random
/// tracks (seeded); returns their ids.
inline std::vector<std::int64_t> writeSyntheticDatabase(const std::string& path, int count, unsigned seed) {
  const core::DroneParameters drone = *core::findDronePreset("thesis-sim");
  const core::DroneModel model = core::makeDroneModel(drone);
  db::PrimitiveStore store(path, db::OpenMode::kCreate);
  store.putModel(drone, db::BinParams{});
  std::mt19937 rng(seed);
  std::vector<db::RawPrimitive> raws;
  for (int i = 0; i < count; ++i) raws.push_back(syntheticPrimitive(randomTrack(rng), model, "thesis-sim"));
  return store.importAll(std::move(raws), 0.01f);
}

/// Overwrites float `index` of primitive `id`'s states blob (13 floats a state) with `value`, as
/// a curator's tool might write it: the blob's length and the schema's CHECKs still hold.
inline void overwriteStoredStateFloat(const std::string& path, std::int64_t id, size_t index, float value) {
  SQLite::Database db(path, SQLite::OPEN_READWRITE);
  SQLite::Statement read(db, "SELECT states FROM primitive WHERE id = ?");
  read.bind(1, id);
  if (!read.executeStep()) throw std::runtime_error("no primitive " + std::to_string(id));
  std::vector<float> states(static_cast<size_t>(read.getColumn(0).getBytes()) / sizeof(float));
  std::memcpy(states.data(), read.getColumn(0).getBlob(), states.size() * sizeof(float));
  states.at(index) = value;
  SQLite::Statement write(db, "UPDATE primitive SET states = ? WHERE id = ?");
  write.bind(1, states.data(), static_cast<int>(states.size() * sizeof(float)));
  write.bind(2, id);
  write.exec();
}

}  // namespace mppi::test
