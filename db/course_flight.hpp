#pragma once
// A whole course's time-optimal flight (Eq. 4.1 through every waypoint of a mission, from its
// start at rest), stored beside the primitives when a mission is prepared (PrepareMission,
// `mppi-db seed`). The primitives of Alg. 3 each start at rest at the waypoint before their
// triplet, so stitched together they are not one flight the drone can keep to; this one is, and
// the controller can follow it by its clock (server/mppi/course_flight_reference.hpp,
// docs/realistic-plant.md). Kept in the course_flight table: states in the world frame at one
// time step, as float32 BLOBs like the primitives'.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/obstacle_cost.hpp"
#include "core/state.hpp"

namespace SQLite {
class Database;
}

namespace mppi::db {

struct CourseFlight {
  std::int64_t id = 0;  ///< 0 until stored
  std::string model;
  std::string course;  ///< courseKey() of the waypoints and obstacles it was solved through
  double tolerance_m = 0.0;
  float time_step_s = 0.01f;
  std::vector<core::State> states;      ///< world frame; states[0] is the mission's start
  std::vector<float> waypoint_times_s;  ///< when the flight passes each waypoint, in order
  std::string solver;                   ///< provenance, as a primitive's `solver`
  float duration() const { return states.empty() ? 0.0f : time_step_s * static_cast<float>(states.size() - 1); }
};

/// FNV-1a over `salt` and then the bits of the course's coordinates (start, then `count`
/// waypoints): the same course gives the same value on every run and machine.
std::uint64_t courseHash(core::Vec3 start, const core::Vec3* waypoints, size_t count, const std::string& salt = "");

/// The obstacles and the clearance kept from them as text that marks a course (shape and the
/// bits of every field); "" for none, so that a course without obstacles keeps the marks it had
/// before they were solved around.
std::string obstacleKey(const std::vector<core::Obstacle>& obstacles, double clearance_m);

/// What identifies a course for its flight: its waypoints and obstacles, bit for bit (a hex
/// FNV-1a hash). The start is not part of it: a session starts wherever its drone is, and the
/// flight is only used when that is the flight's own start (CourseFlightReference::fits).
std::string courseKey(const std::vector<core::Vec3>& waypoints, const std::vector<core::Obstacle>& obstacles);

/// Stores `flight` for drone model `model_id`, replacing the one solved before for the same
/// course and tolerance; returns its id.
std::int64_t storeCourseFlight(SQLite::Database& db, std::int64_t model_id, const CourseFlight& flight);

/// The stored flight of a course at a tolerance, if any (files older than schema 4 have none).
std::optional<CourseFlight> findCourseFlight(SQLite::Database& db, const std::string& model, const std::string& course,
                                             double tolerance_m);

/// Whether the file attached as `schema` has the course_flight table (older than schema 4: not).
bool hasCourseFlightTable(SQLite::Database& db, const std::string& schema = "main");

/// Every stored flight (the in-memory index loads them with the primitives).
std::vector<CourseFlight> loadCourseFlights(SQLite::Database& db);

}  // namespace mppi::db
