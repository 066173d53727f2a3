#include "db/primitive_json.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "db/stop_signals_held.hpp"

namespace mppi::db {
namespace {

using nlohmann::json;

std::vector<float> numbers(const json& j, size_t n, const std::string& what) {
  if (!j.is_array() || j.size() != n)
    throw std::runtime_error(what + " must be an array of " + std::to_string(n) + " numbers");
  std::vector<float> out;
  for (const auto& v : j) {
    if (!v.is_number()) throw std::runtime_error(what + " must hold numbers");
    out.push_back(v.get<float>());
  }
  return out;
}

RawPrimitive parseOne(const json& j, const std::string& where) {
  RawPrimitive raw;
  Primitive& p = raw.primitive;
  p.model = j.at("model").get<std::string>();
  const json& w = j.at("waypoints");
  if (!w.is_array() || w.size() != 3) throw std::runtime_error(where + ".waypoints must hold w1, w2, w3");
  for (int i = 0; i < 3; ++i) {
    const auto v = numbers(w[i], 3, where + ".waypoints[" + std::to_string(i) + "]");
    p.waypoints[i] = {v[0], v[1], v[2]};
  }
  const json& states = j.at("states");
  if (!states.is_array()) throw std::runtime_error(where + ".states must be an array");
  for (size_t i = 0; i < states.size(); ++i) {
    const auto v = numbers(states[i], 13, where + ".states[" + std::to_string(i) + "]");
    core::State s;
    s.position = {v[0], v[1], v[2]};
    s.orientation = {v[3], v[4], v[5], v[6]};
    const float n = std::sqrt(core::dot(s.orientation, s.orientation));
    if (!(std::abs(n - 1.0f) < 1e-3f))
      throw std::runtime_error(where + ".states[" + std::to_string(i) + "]: quaternion is not unit");
    s.orientation = core::normalized(s.orientation);
    s.velocity = {v[7], v[8], v[9]};
    s.body_rate = {v[10], v[11], v[12]};
    p.states.push_back(s);
  }
  if (j.contains("rotor_thrusts_n"))
    for (size_t i = 0; i < j["rotor_thrusts_n"].size(); ++i) {
      const auto v = numbers(j["rotor_thrusts_n"][i], 4, where + ".rotor_thrusts_n[" + std::to_string(i) + "]");
      p.rotor_thrusts.push_back({v[0], v[1], v[2], v[3]});
    }
  if (j.contains("controls"))
    for (size_t i = 0; i < j["controls"].size(); ++i) {
      const auto v = numbers(j["controls"][i], 4, where + ".controls[" + std::to_string(i) + "]");
      p.controls.push_back({v[0], {v[1], v[2], v[3]}});
    }
  if (j.contains("times_s"))
    raw.times = j["times_s"].get<std::vector<double>>();
  else
    p.time_step_s = j.at("time_step_s").get<float>();
  if (j.contains("provenance")) {
    const json& pr = j["provenance"];
    p.provenance.solver = pr.value("solver", "");
    p.provenance.tolerance_m = pr.value("tolerance_m", 0.0);
    p.provenance.seed = pr.value("seed", std::int64_t{0});
    p.provenance.compute_time_s = pr.value("compute_time_s", 0.0);
  }
  return raw;
}

}  // namespace

std::vector<RawPrimitive> readPrimitivesJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  return parsePrimitivesJson(text.str(), path);
}

std::vector<RawPrimitive> parsePrimitivesJson(const std::string& text, const std::string& name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error(name + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::runtime_error(name + ": the top level must be an object");
  if (!j.contains("format") || j["format"] != "mppi-primitives")
    throw std::runtime_error(name + ": \"format\" must be \"mppi-primitives\"");
  if (!j.contains("version") || j["version"] != 1)
    throw std::runtime_error(name + ": unsupported version (expected 1)");
  if (!j.contains("primitives") || !j["primitives"].is_array())
    throw std::runtime_error(name + ": \"primitives\" must be an array");
  std::vector<RawPrimitive> out;
  const json& list = j["primitives"];
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = "primitives[" + std::to_string(i) + "]";
    try {
      out.push_back(parseOne(list[i], where));
    } catch (const json::exception& e) {
      throw std::runtime_error(name + ": " + where + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(name + ": " + e.what());
    }
  }
  return out;
}

namespace {

json primitiveJson(const Primitive& p, const std::vector<double>& times) {
  json e;
  e["model"] = p.model;
  e["waypoints"] = json::array();
  for (const auto& w : p.waypoints) e["waypoints"].push_back({w.x, w.y, w.z});
  if (times.empty())
    e["time_step_s"] = p.time_step_s;
  else
    e["times_s"] = times;
  e["states"] = json::array();
  for (const auto& s : p.states)
    e["states"].push_back({s.position.x, s.position.y, s.position.z, s.orientation.w, s.orientation.x, s.orientation.y,
                           s.orientation.z, s.velocity.x, s.velocity.y, s.velocity.z, s.body_rate.x, s.body_rate.y,
                           s.body_rate.z});
  e["rotor_thrusts_n"] = json::array();
  for (const auto& t : p.rotor_thrusts) e["rotor_thrusts_n"].push_back({t[0], t[1], t[2], t[3]});
  if (!p.controls.empty()) {
    e["controls"] = json::array();
    for (const auto& c : p.controls) e["controls"].push_back({c.thrust, c.body_rate.x, c.body_rate.y, c.body_rate.z});
  }
  e["provenance"] = {{"solver", p.provenance.solver},
                     {"tolerance_m", p.provenance.tolerance_m},
                     {"seed", p.provenance.seed},
                     {"compute_time_s", p.provenance.compute_time_s}};
  return e;
}

void writeJson(const json& j, const std::string& path) {
  // A folder given as the file made a .tmp beside it that rename could not move, and the export
  // still said it was written.
  if (std::filesystem::is_directory(path))
    throw std::runtime_error(path + ": is a folder; name the JSON file to write");
  const std::string tmp = path + ".tmp";
  const StopSignalsHeld held;  // from here to the rename: the old file or the new one, no FILE.tmp
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error(path + ": cannot write " + tmp);
    out << j.dump() << "\n";
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed (disk full?)");
    }
  }
  // Nothing half-written is left under the real name.
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot replace it with the written " + tmp + " (" + why + ")");
  }
}

json document() {
  json j;
  j["format"] = "mppi-primitives";
  j["version"] = 1;
  j["primitives"] = json::array();
  return j;
}

}  // namespace

void writePrimitivesJson(const std::vector<Primitive>& primitives, const std::string& path) {
  json j = document();
  for (const auto& p : primitives) j["primitives"].push_back(primitiveJson(p, {}));
  writeJson(j, path);
}

void writePrimitivesJson(const std::vector<RawPrimitive>& primitives, const std::string& path) {
  json j = document();
  for (const auto& r : primitives) j["primitives"].push_back(primitiveJson(r.primitive, r.times));
  writeJson(j, path);
}

}  // namespace mppi::db
