#include "core/track.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

namespace mppi::core {
namespace {

bool inside(core::Vec3 p, const TrackGeneratorParams& g) {
  return p.x >= g.box_min.x && p.x <= g.box_max.x && p.y >= g.box_min.y && p.y <= g.box_max.y &&
         p.z >= g.box_min.z && p.z <= g.box_max.z;
}

core::Vec3 vec3From(const nlohmann::json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw std::runtime_error(what + " must be an array of three numbers");
  const core::Vec3 v{j[0].get<float>(), j[1].get<float>(), j[2].get<float>()};
  if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) throw std::runtime_error(what + " must be finite");
  return v;
}

}  // namespace

Track generateTrack(const TrackGeneratorParams& g, std::uint64_t seed) {
  if (g.waypoints < 1) throw std::invalid_argument("track: waypoints must be >= 1");
  if (!(g.r_min_m > 0.0f) || !(g.r_max_m >= g.r_min_m)) throw std::invalid_argument("track: need 0 < r_min <= r_max");
  if (!inside(g.start, g)) throw std::invalid_argument("track: start must lie inside the bounding box");
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> radius(g.r_min_m, g.r_max_m);
  Track t;
  t.name = "generated-" + std::to_string(seed);
  t.start = g.start;
  core::Vec3 last = g.start;
  for (int i = 0; i < g.waypoints; ++i) {
    core::Vec3 next;
    int tries = 0;
    do {  // rejection sampling keeps the direction uniform among those that stay in the box
      if (++tries > 10000) throw std::invalid_argument("track: bounding box too small for r_min");
      core::Vec3 n{normal(rng), normal(rng), normal(rng)};
      const float len = core::norm(n);
      if (len < 1e-6f) continue;
      next = last + (radius(rng) / len) * n;
    } while (!inside(next, g));
    t.waypoints.push_back(next);
    last = next;
  }
  return t;
}

Track loadTrack(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("track file " + path + ": cannot open");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("track file " + path + ": not valid JSON (" + e.what() + ")");
  }
  try {
    Track t;
    t.name = j.value("name", path);
    if (!j.contains("start")) throw std::runtime_error("missing \"start\"");
    t.start = vec3From(j["start"], "\"start\"");
    if (!j.contains("waypoints") || !j["waypoints"].is_array() || j["waypoints"].empty())
      throw std::runtime_error("\"waypoints\" must be a non-empty array");
    for (size_t i = 0; i < j["waypoints"].size(); ++i)
      t.waypoints.push_back(vec3From(j["waypoints"][i], "\"waypoints\"[" + std::to_string(i) + "]"));
    return t;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("track file " + path + ": " + e.what());
  }
}

std::string trackToJson(const Track& t) {
  nlohmann::json j;
  j["name"] = t.name;
  j["start"] = {t.start.x, t.start.y, t.start.z};
  j["waypoints"] = nlohmann::json::array();
  for (const auto& w : t.waypoints) j["waypoints"].push_back({w.x, w.y, w.z});
  return j.dump(2);
}

void saveTrack(const Track& t, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << trackToJson(t) << "\n";
}

}  // namespace mppi::core
