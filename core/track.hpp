#pragma once
// Tracks of 3D waypoints: generated as in thesis Fig. 4.2 / Alg. 3 (each waypoint a random
// direction, uniform on the sphere, at a distance uniform in [r_min, r_max] from the previous
// one, inside a bounding box), or read from a JSON file.
#include <cstdint>
#include <string>
#include <vector>

#include "core/obstacle_cost.hpp"
#include "core/vec_math.hpp"

namespace mppi::core {

/// Where a flight of the track may go: above the ground and inside the box. A drone that leaves
/// them has crashed (sim_client counts the run as failed, whatever it passed).
struct TrackBounds {
  float ground_z = 0.0f;              ///< the ground's height [m]
  Vec3 box_min{-1e4f, -1e4f, -1e4f};  ///< the flight box [m]
  Vec3 box_max{1e4f, 1e4f, 1e4f};
};

struct Track {
  std::string name;
  Vec3 start;
  std::vector<Vec3> waypoints;
  TrackBounds bounds;
  std::vector<Obstacle> obstacles;  ///< costed by the controller (Eq. 5.1), collisions counted by the simulator
};

/// The box around the start and the waypoints grown by `margin_m` on every side (for tracks
/// that give none); the ground stays as it is.
TrackBounds boundsAround(const Track& track, float margin_m, float ground_z = 0.0f);

struct TrackGeneratorParams {
  int waypoints = 11;
  float r_min_m = 3.0f;
  float r_max_m = 6.0f;
  Vec3 box_min{-10.0f, -10.0f, 0.0f};  ///< 20 x 20 x 20 m box as in thesis 5.1
  Vec3 box_max{10.0f, 10.0f, 20.0f};
  Vec3 start{0.0f, 0.0f, 10.0f};
  /// Waypoints stay this far above box_min.z (the ground): a waypoint 0.11 m above the ground
  /// asks the drone to skim it. 0 reproduces the thesis's generator (the primitive generator).
  float min_height_m = 1.0f;
  /// Flights of a generated track may leave the box by this much before they count as crashed.
  float box_margin_m = 5.0f;
};

/// Deterministic for a seed. Throws std::invalid_argument for impossible parameters.
Track generateTrack(const TrackGeneratorParams& params, std::uint64_t seed);

/// JSON: {"name": "...", "start": [x, y, z], "waypoints": [[x, y, z], ...], optionally
/// "ground_z": z, "box": [[x, y, z], [x, y, z]] (default: 10 m around start and waypoints) and
/// "obstacles": [{"shape": "cylinder", "center": [x, y], "radius": r, "z_range": [z0, z1]},
/// {"shape": "sphere", "center": [x, y, z], "radius": r}, {"shape": "box", "min": [..], "max": [..]}]
/// (a cylinder without z_range is unbounded in z).
/// Throws std::runtime_error naming the file and the problem.
Track loadTrack(const std::string& path);
/// The same from JSON text (a track inside another file); errors start with `where`, and a track
/// without "name" is called `default_name`.
Track parseTrack(const std::string& json_text, const std::string& where, const std::string& default_name);
void saveTrack(const Track& track, const std::string& path);
std::string trackToJson(const Track& track);

}  // namespace mppi::core
