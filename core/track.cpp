#include "core/track.hpp"

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>

namespace mppi::core {
namespace {

bool inside(core::Vec3 p, const TrackGeneratorParams& g) {
  return p.x >= g.box_min.x && p.x <= g.box_max.x && p.y >= g.box_min.y && p.y <= g.box_max.y &&
         p.z >= g.box_min.z + g.min_height_m && p.z <= g.box_max.z;
}

constexpr float kDefaultFileTrackMargin = 10.0f;

core::Vec3 vec3From(const nlohmann::json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw std::runtime_error(what + " must be an array of three numbers");
  const core::Vec3 v{j[0].get<float>(), j[1].get<float>(), j[2].get<float>()};
  if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
    throw std::runtime_error(what + " must be finite");
  return v;
}

/// A misspelt key ("obstacle" for "obstacles") would otherwise be ignored without a word, and the
/// flight would miss what the user meant to fly (a pillar flown straight through).
void rejectUnknownKeys(const nlohmann::json& j, std::initializer_list<const char*> known, const std::string& what) {
  for (const auto& item : j.items()) {
    bool found = false;
    for (const char* k : known) found = found || item.key() == k;
    if (found) continue;
    std::string list;
    for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + "\"" + k + "\"";
    throw std::runtime_error(what + ": unknown key \"" + item.key() + "\" (known: " + list + ")");
  }
}

float positiveNumber(const nlohmann::json& j, const char* key, const std::string& what) {
  if (!j.contains(key) || !j[key].is_number() || !(j[key].get<float>() > 0.0f) || !std::isfinite(j[key].get<float>()))
    throw std::runtime_error(what + "." + key + " must be a positive number");
  return j[key].get<float>();
}

Obstacle obstacleFrom(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object() || !j.contains("shape") || !j["shape"].is_string())
    throw std::runtime_error(what + " must be an object with \"shape\": \"cylinder\", \"sphere\" or \"box\"");
  const std::string shape = j["shape"].get<std::string>();
  if (shape == "cylinder") {
    rejectUnknownKeys(j, {"shape", "center", "radius", "z_range"}, what);
    if (!j.contains("center") || !j["center"].is_array() || j["center"].size() != 2 || !j["center"][0].is_number() ||
        !j["center"][1].is_number())
      throw std::runtime_error(what + ".center must be [x, y] (a vertical axis)");
    Obstacle o =
        Obstacle::cylinder(j["center"][0].get<float>(), j["center"][1].get<float>(), positiveNumber(j, "radius", what));
    if (j.contains("z_range")) {
      if (!j["z_range"].is_array() || j["z_range"].size() != 2 || !j["z_range"][0].is_number() ||
          !j["z_range"][1].is_number() || j["z_range"][0].get<float>() > j["z_range"][1].get<float>())
        throw std::runtime_error(what + ".z_range must be [z_min, z_max] with z_min <= z_max");
      o.z_min = j["z_range"][0].get<float>();
      o.z_max = j["z_range"][1].get<float>();
    }
    return o;
  }
  if (shape == "sphere") {
    rejectUnknownKeys(j, {"shape", "center", "radius"}, what);
    if (!j.contains("center")) throw std::runtime_error(what + ".center is missing");
    return Obstacle::sphere(vec3From(j["center"], what + ".center"), positiveNumber(j, "radius", what));
  }
  if (shape == "box") {
    rejectUnknownKeys(j, {"shape", "min", "max"}, what);
    if (!j.contains("min") || !j.contains("max")) throw std::runtime_error(what + " needs \"min\" and \"max\" corners");
    const Vec3 lo = vec3From(j["min"], what + ".min"), hi = vec3From(j["max"], what + ".max");
    if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
      throw std::runtime_error(what + ": min must be below max on every axis");
    return Obstacle::box(lo, hi);
  }
  throw std::runtime_error(what + ".shape \"" + shape + "\" is not cylinder, sphere or box");
}

nlohmann::json obstacleToJson(const Obstacle& o) {
  switch (o.shape) {
    case ObstacleShape::kCylinder: {
      nlohmann::json j{{"shape", "cylinder"}, {"center", {o.center.x, o.center.y}}, {"radius", o.radius}};
      if (o.z_min > Obstacle{}.z_min || o.z_max < Obstacle{}.z_max) j["z_range"] = {o.z_min, o.z_max};
      return j;
    }
    case ObstacleShape::kSphere:
      return {{"shape", "sphere"}, {"center", {o.center.x, o.center.y, o.center.z}}, {"radius", o.radius}};
    case ObstacleShape::kBox: {
      const Vec3 lo = o.center - o.half_size, hi = o.center + o.half_size;
      return {{"shape", "box"}, {"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}};
    }
  }
  return {};
}

}  // namespace

Track generateTrack(const TrackGeneratorParams& g, std::uint64_t seed) {
  if (g.waypoints < 1) throw std::invalid_argument("track: waypoints must be >= 1");
  if (!(g.r_min_m > 0.0f) || !(g.r_max_m >= g.r_min_m)) throw std::invalid_argument("track: need 0 < r_min <= r_max");
  if (!(g.min_height_m >= 0.0f) || g.box_min.z + g.min_height_m > g.box_max.z)
    throw std::invalid_argument("track: min_height_m must be in [0, box height]");
  if (!inside(g.start, g))
    throw std::invalid_argument("track: start must lie inside the bounding box (min_height_m above its floor)");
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
  const Vec3 margin{g.box_margin_m, g.box_margin_m, g.box_margin_m};
  t.bounds.ground_z = g.box_min.z;
  t.bounds.box_min = g.box_min - margin;
  t.bounds.box_max = g.box_max + margin;
  return t;
}

TrackBounds boundsAround(const Track& track, float margin_m, float ground_z) {
  TrackBounds b;
  b.ground_z = ground_z;
  Vec3 lo = track.start, hi = track.start;
  for (const Vec3& w : track.waypoints) {
    lo = {std::fmin(lo.x, w.x), std::fmin(lo.y, w.y), std::fmin(lo.z, w.z)};
    hi = {std::fmax(hi.x, w.x), std::fmax(hi.y, w.y), std::fmax(hi.z, w.z)};
  }
  const Vec3 m{margin_m, margin_m, margin_m};
  b.box_min = lo - m;
  b.box_max = hi + m;
  return b;
}

Track loadTrack(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("track file " + path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return parseTrack(text.str(), "track file " + path, path);
}

Track parseTrack(const std::string& json_text, const std::string& where, const std::string& default_name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(where + ": not valid JSON (" + e.what() + ")");
  }
  try {
    if (!j.is_object()) throw std::runtime_error("must be a JSON object {\"start\": ..., \"waypoints\": ...}");
    rejectUnknownKeys(j, {"name", "start", "waypoints", "ground_z", "box", "obstacles"}, "the track");
    Track t;
    if (j.contains("name") && !j["name"].is_string()) throw std::runtime_error("\"name\" must be a string");
    t.name = j.value("name", default_name);
    if (!j.contains("start")) throw std::runtime_error("missing \"start\"");
    t.start = vec3From(j["start"], "\"start\"");
    if (!j.contains("waypoints") || !j["waypoints"].is_array() || j["waypoints"].empty())
      throw std::runtime_error("\"waypoints\" must be a non-empty array");
    for (size_t i = 0; i < j["waypoints"].size(); ++i)
      t.waypoints.push_back(vec3From(j["waypoints"][i], "\"waypoints\"[" + std::to_string(i) + "]"));
    float ground = 0.0f;
    if (j.contains("ground_z")) {
      if (!j["ground_z"].is_number()) throw std::runtime_error("\"ground_z\" must be a number");
      ground = j["ground_z"].get<float>();
    }
    t.bounds = boundsAround(t, kDefaultFileTrackMargin, ground);
    if (j.contains("box")) {
      if (!j["box"].is_array() || j["box"].size() != 2)
        throw std::runtime_error("\"box\" must be [[x, y, z], [x, y, z]]");
      t.bounds.box_min = vec3From(j["box"][0], "\"box\"[0]");
      t.bounds.box_max = vec3From(j["box"][1], "\"box\"[1]");
    }
    if (j.contains("obstacles")) {
      if (!j["obstacles"].is_array()) throw std::runtime_error("\"obstacles\" must be an array");
      for (size_t i = 0; i < j["obstacles"].size(); ++i)
        t.obstacles.push_back(obstacleFrom(j["obstacles"][i], "\"obstacles\"[" + std::to_string(i) + "]"));
    }
    for (const Vec3& w : t.waypoints)
      if (w.z <= t.bounds.ground_z) throw std::runtime_error("a waypoint lies at or below the ground (ground_z)");
    return t;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
}

std::string trackToJson(const Track& t) {
  nlohmann::json j;
  j["name"] = t.name;
  j["start"] = {t.start.x, t.start.y, t.start.z};
  j["waypoints"] = nlohmann::json::array();
  for (const auto& w : t.waypoints) j["waypoints"].push_back({w.x, w.y, w.z});
  j["ground_z"] = t.bounds.ground_z;
  j["box"] = {{t.bounds.box_min.x, t.bounds.box_min.y, t.bounds.box_min.z},
              {t.bounds.box_max.x, t.bounds.box_max.y, t.bounds.box_max.z}};
  if (!t.obstacles.empty()) {
    j["obstacles"] = nlohmann::json::array();
    for (const Obstacle& o : t.obstacles) j["obstacles"].push_back(obstacleToJson(o));
  }
  return j.dump(2);
}

void saveTrack(const Track& t, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << trackToJson(t) << "\n";
}

}  // namespace mppi::core
