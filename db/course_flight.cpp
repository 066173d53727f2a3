#include "db/course_flight.hpp"

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "db/primitive.hpp"
#include "db/primitive_store.hpp"

namespace mppi::db {

std::uint64_t courseHash(core::Vec3 start, const core::Vec3* waypoints, size_t count, const std::string& salt) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* data, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(data)[i]) * 1099511628211ull;
  };
  mix(salt.data(), salt.size());
  auto mixVec = [&mix](core::Vec3 v) {
    const float xyz[3] = {v.x, v.y, v.z};
    mix(xyz, sizeof xyz);
  };
  mixVec(start);
  for (size_t w = 0; w < count; ++w) mixVec(waypoints[w]);
  return h;
}

std::string obstacleKey(const std::vector<core::Obstacle>& obstacles, double clearance_m) {
  if (obstacles.empty()) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, " clearance %a", clearance_m);
  std::string key = buf;
  for (const core::Obstacle& o : obstacles) {
    std::snprintf(buf, sizeof buf, " obstacle %d %a %a %a %a %a %a %a %a %a", static_cast<int>(o.shape), o.center.x,
                  o.center.y, o.center.z, o.radius, o.half_size.x, o.half_size.y, o.half_size.z, o.z_min, o.z_max);
    key += buf;
  }
  return key;
}

std::string courseKey(const std::vector<core::Vec3>& waypoints, const std::vector<core::Obstacle>& obstacles) {
  // The obstacles' shape only (clearance 0): the key names the course, not how it was solved.
  const std::uint64_t h = courseHash({}, waypoints.data(), waypoints.size(), "course" + obstacleKey(obstacles, 0.0));
  char hex[20];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::int64_t storeCourseFlight(SQLite::Database& db, std::int64_t model_id, const CourseFlight& f) {
  SQLite::Statement q(db,
                      "INSERT INTO course_flight (model_id, course, tolerance_m, time_step_s, duration_s, "
                      "waypoint_count, state_count, states, waypoint_times, solver) "
                      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10) "
                      "ON CONFLICT (model_id, course, tolerance_m) DO UPDATE SET time_step_s = ?4, duration_s = ?5, "
                      "waypoint_count = ?6, state_count = ?7, states = ?8, waypoint_times = ?9, solver = ?10, "
                      "created_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') RETURNING id");
  q.bind(1, model_id);
  q.bind(2, f.course);
  q.bind(3, f.tolerance_m);
  q.bind(4, static_cast<double>(f.time_step_s));
  q.bind(5, static_cast<double>(f.duration()));
  q.bind(6, static_cast<int>(f.waypoint_times_s.size()));
  q.bind(7, static_cast<int>(f.states.size()));
  q.bind(8, f.states.data(), static_cast<int>(f.states.size() * sizeof(core::State)));
  q.bind(9, f.waypoint_times_s.data(), static_cast<int>(f.waypoint_times_s.size() * sizeof(float)));
  q.bind(10, f.solver);
  q.executeStep();
  return q.getColumn(0).getInt64();
}

namespace {

constexpr const char* kColumns =
    "SELECT f.id, m.name, f.course, f.tolerance_m, f.time_step_s, f.states, f.waypoint_times, f.solver "
    "FROM course_flight f JOIN drone_model m ON m.id = f.model_id";

CourseFlight readFlight(SQLite::Statement& q) {
  CourseFlight f;
  f.id = q.getColumn(0).getInt64();
  f.model = q.getColumn(1).getString();
  f.course = q.getColumn(2).getString();
  f.tolerance_m = q.getColumn(3).getDouble();
  f.time_step_s = static_cast<float>(q.getColumn(4).getDouble());
  const int state_bytes = q.getColumn(5).getBytes();
  const int time_bytes = q.getColumn(6).getBytes();
  if (state_bytes % static_cast<int>(sizeof(core::State)) != 0 || time_bytes % static_cast<int>(sizeof(float)) != 0)
    throw std::runtime_error("course flight " + std::to_string(f.id) + " has inconsistent sample blobs");
  f.states.resize(static_cast<size_t>(state_bytes) / sizeof(core::State));
  f.waypoint_times_s.resize(static_cast<size_t>(time_bytes) / sizeof(float));
  if (state_bytes > 0) std::memcpy(f.states.data(), q.getColumn(5).getBlob(), static_cast<size_t>(state_bytes));
  if (time_bytes > 0) std::memcpy(f.waypoint_times_s.data(), q.getColumn(6).getBlob(), static_cast<size_t>(time_bytes));
  f.solver = q.getColumn(7).getString();
  // A row written with SQL skipped every check: it must not become a reference.
  Primitive p;  // implausibleSamples' argument; the states are moved there and back
  p.states = std::move(f.states);
  std::string implausible = p.states.size() < 2 ? "fewer than two states" : implausibleSamples(p);
  f.states = std::move(p.states);
  const float end = f.duration() + f.time_step_s;
  for (size_t i = 0; i < f.waypoint_times_s.size() && implausible.empty(); ++i) {
    const float t = f.waypoint_times_s[i];
    if (!std::isfinite(t) || t < (i == 0 ? 0.0f : f.waypoint_times_s[i - 1]) || t > end)
      implausible = "waypoint time " + std::to_string(i) + " is not within the flight, in order";
  }
  if (!(f.time_step_s > 0.0f) || !std::isfinite(f.time_step_s)) implausible = "time step must be > 0";
  if (!implausible.empty())
    throw std::runtime_error("course flight " + std::to_string(f.id) + " is not flyable: " + implausible);
  return f;
}

}  // namespace

bool hasCourseFlightTable(SQLite::Database& db, const std::string& schema) {
  return db.execAndGet("SELECT count(*) FROM " + schema +
                       ".sqlite_schema WHERE type = 'table' AND name = 'course_flight'")
             .getInt() > 0;
}

std::optional<CourseFlight> findCourseFlight(SQLite::Database& db, const std::string& model, const std::string& course,
                                             double tolerance_m) {
  if (!hasCourseFlightTable(db)) return std::nullopt;
  SQLite::Statement q(db, std::string(kColumns) + " WHERE m.name = ?1 AND f.course = ?2 AND f.tolerance_m = ?3");
  q.bind(1, model);
  q.bind(2, course);
  q.bind(3, tolerance_m);
  if (!q.executeStep()) return std::nullopt;
  return readFlight(q);
}

std::vector<CourseFlight> loadCourseFlights(SQLite::Database& db) {
  std::vector<CourseFlight> out;
  if (!hasCourseFlightTable(db)) return out;
  SQLite::Statement q(db, std::string(kColumns) + " ORDER BY f.id");
  while (q.executeStep()) out.push_back(readFlight(q));
  return out;
}

}  // namespace mppi::db
