#include "client/flight_meta.hpp"

#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace mppi::client {

std::string metaPathFor(const std::string& csv_path) {
  const std::string suffix = ".csv";
  const bool has_suffix =
      csv_path.size() >= suffix.size() && csv_path.compare(csv_path.size() - suffix.size(), suffix.size(), suffix) == 0;
  return (has_suffix ? csv_path.substr(0, csv_path.size() - suffix.size()) : csv_path) + ".meta.json";
}

void writeFlightMeta(const FlightMeta& meta, const std::string& path) {
  const core::DroneModel m = core::makeDroneModel(meta.drone);
  nlohmann::json j;
  j["track"] = nlohmann::json::parse(core::trackToJson(meta.track));
  j["preset"] = meta.preset;
  j["seed"] = meta.seed;
  j["drone"] = {{"name", meta.drone.name},
                {"thrust_min_n", m.thrust_min},
                {"thrust_max_n", m.thrust_max},
                {"rotor_thrust_min_n", m.rotor_min},
                {"rotor_thrust_max_n", m.rotor_max},
                {"body_rate_xy_max_rad_s", m.rate_xy_max},
                {"body_rate_z_max_rad_s", m.rate_z_max}};
  const v1::ControllerSettings& session = meta.session_settings;
  j["settings"] = {{"waypoint_radius_m", session.waypoint_radius_m()},
                   {"control_period_s", session.control_period_s()},
                   {"reference_speed_m_s", session.reference_speed_m_s()},
                   {"reference", session.reference() == v1::REFERENCE_KIND_PRIMITIVE ? "primitive" : "linear"}};
  std::string settings_json;
  google::protobuf::util::JsonPrintOptions print;
  print.always_print_primitive_fields = true;
  print.preserve_proto_field_names = true;
  if (!google::protobuf::util::MessageToJsonString(meta.session_settings, &settings_json, print).ok())
    throw std::runtime_error("cannot write the session's settings to " + path);
  j["session_settings"] = nlohmann::json::parse(settings_json);
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

RecordedFlight readRecordedFlight(const std::string& meta_path) {
  std::ifstream in(meta_path);
  if (!in) throw std::runtime_error(meta_path + ": cannot open");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(meta_path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("track") || !j.contains("seed") || !j["seed"].is_number_unsigned() ||
      !j.contains("preset") || !j["preset"].is_string())
    throw std::runtime_error(
        meta_path + ": no track, preset and seed in it (an older mppi-sim's?): give --track, --preset and --seed");
  RecordedFlight r;
  r.track = core::parseTrack(j["track"].dump(), meta_path + ", its track", meta_path);
  r.preset = j["preset"].get<std::string>();
  r.seed = j["seed"].get<std::uint64_t>();
  if (j.contains("session_settings")) {
    v1::ControllerSettings settings;
    if (!google::protobuf::util::JsonStringToMessage(j["session_settings"].dump(), &settings).ok())
      throw std::runtime_error(meta_path + ": its session_settings are not the server's settings");
    r.session_settings = settings;
  }
  return r;
}

}  // namespace mppi::client
