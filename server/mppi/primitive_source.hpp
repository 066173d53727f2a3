#pragma once
// Where the controller gets time-optimal motion primitives (thesis 4.2-4.3) while it flies: an
// interface in the MPPI layer, implemented over the server's live index in the service layer
// (server/service/live_primitive_source.hpp), so that the MPPI layer depends on neither the
// database nor the wire. The primitive reference builds on it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/obstacle_cost.hpp"
#include "core/state.hpp"

namespace mppi {

/// A stored primitive through (w1, w2, w3) as Alg. 6 returns it: rotated about z and moved to
/// w1, a state every time_step_s.
struct PrimitiveMatch {
  std::int64_t primitive_id = 0;
  bool from_neighbour_bin = false;  ///< the bin of w2 - w1 was empty; found in a neighbour
  float time_step_s = 0.0f;
  int w2_index = 0;  ///< sample nearest to w2
  int w3_index = 0;  ///< sample nearest to w3 after it
  std::vector<core::State> states;
  std::vector<core::Control> controls;  ///< the stored (F_t, omega_d), one per state; may be empty
};

/// A prepared mission's whole-course time-optimal flight (db/course_flight.hpp): the world-frame
/// states from the mission's start, one every time_step_s, and when it passes each waypoint.
struct CourseFlightMatch {
  std::int64_t flight_id = 0;
  double tolerance_m = 0.0;
  float time_step_s = 0.0f;
  std::vector<core::State> states;
  std::vector<float> waypoint_times_s;
  float duration() const { return states.empty() ? 0.0f : time_step_s * static_cast<float>(states.size() - 1); }
};

class PrimitiveSource {
 public:
  virtual ~PrimitiveSource() = default;
  /// The best stored primitive of drone model `model` for the triplet, or nothing when Alg. 6
  /// finds none (unknown model, empty bins): the caller falls back to linear interpolation, as
  /// the thesis does. Never touches SQLite on the caller's thread.
  virtual std::optional<PrimitiveMatch> find(const std::string& model, core::Vec3 w1, core::Vec3 w2,
                                             core::Vec3 w3) const = 0;
  /// The stored flight of exactly this course (waypoints and obstacles, bit for bit) for drone
  /// model `model` solved within at most `max_tolerance_m` of each waypoint (the loosest such),
  /// or nothing. Never touches SQLite on the caller's thread.
  virtual std::optional<CourseFlightMatch> findCourseFlight(const std::string& /*model*/,
                                                            const std::vector<core::Vec3>& /*waypoints*/,
                                                            const std::vector<core::Obstacle>& /*obstacles*/,
                                                            double /*max_tolerance_m*/) const {
    return std::nullopt;
  }
  /// How many primitives drone model `model` has (0 for an unknown model).
  virtual std::size_t primitiveCount(const std::string& model) const = 0;
};

}  // namespace mppi
