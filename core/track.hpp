#pragma once
// Tracks of 3D waypoints: generated as in thesis Fig. 4.2 / Alg. 3 (each waypoint a random
// direction, uniform on the sphere, at a distance uniform in [r_min, r_max] from the previous
// one, inside a bounding box), or read from a JSON file.
#include <cstdint>
#include <string>
#include <vector>

#include "core/vec_math.hpp"

namespace mppi::core {

struct Track {
  std::string name;
  Vec3 start;
  std::vector<Vec3> waypoints;
};

struct TrackGeneratorParams {
  int waypoints = 11;
  float r_min_m = 3.0f;
  float r_max_m = 6.0f;
  Vec3 box_min{-10.0f, -10.0f, 0.0f};  ///< 20 x 20 x 20 m box as in thesis 5.1
  Vec3 box_max{10.0f, 10.0f, 20.0f};
  Vec3 start{0.0f, 0.0f, 10.0f};
};

/// Deterministic for a seed. Throws std::invalid_argument for impossible parameters.
Track generateTrack(const TrackGeneratorParams& params, std::uint64_t seed);

/// JSON: {"name": "...", "start": [x, y, z], "waypoints": [[x, y, z], ...]}.
/// Throws std::runtime_error naming the file and the problem.
Track loadTrack(const std::string& path);
void saveTrack(const Track& track, const std::string& path);
std::string trackToJson(const Track& track);

}  // namespace mppi::core
