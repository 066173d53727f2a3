#include "server/service/request_validation.hpp"

#include <cmath>
#include <cstdio>

#include "core/dynamics.hpp"
#include "core/preset_settings.hpp"
#include "proto/wire/wire.hpp"

namespace mppi::service {
namespace {

grpc::Status invalid(const std::string& message) { return {grpc::StatusCode::INVALID_ARGUMENT, message}; }

bool finite(const v1::Vector3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
double norm(const v1::Vector3& v) { return std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z()); }
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);  // "10000", "0.5": not std::to_string's "10000.000000"
  return buf;
}

grpc::Status parseDrone(const v1::SessionConfig& config, core::DroneParameters* out) {
  switch (config.drone_case()) {
    case v1::SessionConfig::kPreset: {
      const auto preset = core::findDronePreset(config.preset());
      if (!preset) return invalid("config.preset: unknown drone preset (GetCapabilities lists them)");
      *out = *preset;
      return grpc::Status::OK;
    }
    case v1::SessionConfig::kModel: {
      const auto& m = config.model();
      if (!finite(m.inertia_kg_m2())) return invalid("config.model.inertia_kg_m2 must be finite");
      core::DroneParameters p = wire::fromProto(m);
      if (p.name.empty()) p.name = "custom";
      const std::string error = core::validateDroneParameters(p);
      if (!error.empty()) return invalid("config.model." + error);
      // Primitives are found by the model's name: a model named like a preset with other
      // parameters would fly the preset's primitives for another drone (a fuzzer finding). The
      // preset's own parameters under its name are fine.
      if (const auto preset = core::findDronePreset(p.name)) {
        if (const std::string diff = core::droneDifference(p, *preset); !diff.empty())
          return invalid("config.model.name: '" + p.name + "' is a preset's name, but its " + diff +
                         " in the preset; name the model otherwise or set preset: '" + p.name + "'");
      }
      *out = p;
      return grpc::Status::OK;
    }
    default:
      return invalid("config.drone: set either preset or model");
  }
}

/// The waypoints of a config or an update (both have waypoints_m), checked and converted.
template <class Message>
grpc::Status parseWaypoints(const Message& m, const std::string& prefix, const RequestLimits& limits,
                            std::vector<core::Vec3>* out) {
  if (m.waypoints_m_size() > limits.max_waypoints)
    return invalid(prefix + ".waypoints_m: at most " + std::to_string(limits.max_waypoints) + " waypoints");
  const std::string bound = number(limits.max_abs_position_m);
  for (int i = 0; i < m.waypoints_m_size(); ++i) {
    if (!finiteWithin(m.waypoints_m(i), limits.max_abs_position_m))
      return invalid(prefix + ".waypoints_m[" + std::to_string(i) + "] must be finite with coordinates within +-" +
                     bound + " m");
    out->push_back(wire::fromProto(m.waypoints_m(i)));
  }
  return grpc::Status::OK;
}

/// The obstacles of every shape of a config or an update, checked and converted.
template <class Message>
grpc::Status parseObstacles(const Message& config, const std::string& prefix, const RequestLimits& limits,
                            std::vector<core::Obstacle>* out) {
  const int obstacle_count = config.obstacles_size() + config.sphere_obstacles_size() + config.box_obstacles_size();
  if (obstacle_count > limits.max_obstacles)
    return invalid(prefix + ".obstacles, sphere_obstacles and box_obstacles: at most " +
                   std::to_string(limits.max_obstacles) + " obstacles together");
  const std::string bound = number(limits.max_abs_position_m);
  const double b = limits.max_abs_position_m;
  auto coordinateOk = [b](double v) { return std::isfinite(v) && std::abs(v) <= b; };
  auto radiusOk = [&limits](double r) { return std::isfinite(r) && r > 0.0 && r <= limits.max_obstacle_radius_m; };
  const std::string radius_range = "(0, " + number(limits.max_obstacle_radius_m) + "]";
  for (int i = 0; i < config.obstacles_size(); ++i) {
    const auto& o = config.obstacles(i);
    const std::string field = prefix + ".obstacles[" + std::to_string(i) + "]";
    if (!coordinateOk(o.center_x_m()) || !coordinateOk(o.center_y_m()) || !coordinateOk(o.z_min_m()) ||
        !coordinateOk(o.z_max_m()))
      return invalid(field + " must be finite with coordinates within +-" + bound + " m");
    if (!radiusOk(o.radius_m())) return invalid(field + ".radius_m must be in " + radius_range);
    // Both 0: unbounded in z. Otherwise a height: equal bounds made a cylinder of no height.
    const bool unbounded = o.z_min_m() == 0.0 && o.z_max_m() == 0.0;
    if (!unbounded && !(static_cast<float>(o.z_max_m()) > static_cast<float>(o.z_min_m())))
      return invalid(field + ".z_max_m must be above z_min_m (both 0: unbounded in z)");
    out->push_back(wire::fromProto(o));
  }
  for (int i = 0; i < config.sphere_obstacles_size(); ++i) {
    const auto& o = config.sphere_obstacles(i);
    const std::string field = prefix + ".sphere_obstacles[" + std::to_string(i) + "]";
    if (!o.has_center_m() || !finiteWithin(o.center_m(), b))
      return invalid(field + ".center_m is required, finite with coordinates within +-" + bound + " m");
    if (!radiusOk(o.radius_m())) return invalid(field + ".radius_m must be in " + radius_range);
    out->push_back(wire::fromProto(o));
  }
  for (int i = 0; i < config.box_obstacles_size(); ++i) {
    const auto& o = config.box_obstacles(i);
    const std::string field = prefix + ".box_obstacles[" + std::to_string(i) + "]";
    if (!o.has_min_m() || !o.has_max_m() || !finiteWithin(o.min_m(), b) || !finiteWithin(o.max_m(), b))
      return invalid(field + ".min_m and max_m are required, finite with coordinates within +-" + bound + " m");
    // Compared as the float the costs use: 1 and 1 + 1e-12 were a box of no width.
    const auto below = [](double lo, double hi) { return static_cast<float>(lo) < static_cast<float>(hi); };
    if (!(below(o.min_m().x(), o.max_m().x()) && below(o.min_m().y(), o.max_m().y()) &&
          below(o.min_m().z(), o.max_m().z())))
      return invalid(field + ": min_m must be below max_m on every axis");
    out->push_back(wire::fromProto(o));
  }
  return grpc::Status::OK;
}

}  // namespace

grpc::Status parseMissionObstacles(const v1::PrepareMissionRequest& request, const RequestLimits& limits,
                                   std::vector<core::Obstacle>* out) {
  return parseObstacles(request, "request", limits, out);
}

bool finiteWithin(const v1::Vector3& v, double bound) {
  return finite(v) && std::abs(v.x()) <= bound && std::abs(v.y()) <= bound && std::abs(v.z()) <= bound;
}

bool dynamicsStayFinite(const core::DroneModel& m, float step_s) {
  // Every extreme command the rollouts can clamp to, held for a horizon from hover: parameters
  // each in range can still make the rollouts non-finite (an arm of 10 m with 1e5 N rotors on a
  // 1e-6 kg m^2 axis), which ended the session INTERNAL at its first state.
  const float rates[2] = {-1.0f, 1.0f};
  for (const float thrust : {m.thrust_min, m.thrust_max})
    for (const float rx : rates)
      for (const float ry : rates)
        for (const float rz : rates) {
          core::State x;  // at rest, level
          const core::Control u{thrust, {rx * m.rate_xy_max, ry * m.rate_xy_max, rz * m.rate_z_max}};
          for (int j = 0; j < 50; ++j) {
            x = core::step(m, x, u, step_s);
            if (!core::allFinite(x)) return false;
          }
        }
  return true;
}

grpc::Status parseSessionConfig(const v1::SessionConfig& config, const core::MppiSettings& defaults,
                                const RequestLimits& limits, ParsedSession* out) {
  grpc::Status st = parseDrone(config, &out->drone);
  if (!st.ok()) return st;
  out->settings = defaults;
  if (config.drone_case() == v1::SessionConfig::kPreset) core::applyPresetSettings(config.preset(), &out->settings);
  wire::applyProto(config.settings(), &out->settings);
  if (const std::string error = core::validateSettings(out->settings); !error.empty()) return invalid(error);
  if (!dynamicsStayFinite(core::makeDroneModel(out->drone), out->settings.step_s))
    return invalid("config.model: its dynamics (Eq. 2.10-2.19) are not finite at its own limits over steps of " +
                   number(out->settings.step_s) +
                   " s: check inertia_kg_m2, arm_length_m and the rotor thrusts, or lower settings.step_s");
  if (config.waypoints_m_size() == 0) return invalid("config.waypoints_m must not be empty");
  out->task = {};
  st = parseWaypoints(config, "config", limits, &out->task.waypoints);
  if (!st.ok()) return st;
  st = parseObstacles(config, "config", limits, &out->task.obstacles);
  if (!st.ok()) return st;
  out->backend = config.backend().empty() ? "auto" : config.backend();
  return grpc::Status::OK;
}

grpc::Status parseDroneState(const v1::DroneState& s, const RequestLimits& limits, core::State* out) {
  if (!s.has_position_m() || !s.has_orientation() || !s.has_velocity_m_s() || !s.has_body_rate_rad_s())
    return invalid("state: position_m, orientation, velocity_m_s and body_rate_rad_s are required");
  if (!finiteWithin(s.position_m(), limits.max_abs_position_m))
    return invalid("state.position_m must be finite with coordinates within +-" + number(limits.max_abs_position_m) +
                   " m");
  if (!finite(s.velocity_m_s()) || norm(s.velocity_m_s()) > limits.max_speed_m_s)
    return invalid("state.velocity_m_s must be finite with a norm of at most " + number(limits.max_speed_m_s) + " m/s");
  if (!finite(s.body_rate_rad_s()) || norm(s.body_rate_rad_s()) > limits.max_body_rate_rad_s)
    return invalid("state.body_rate_rad_s must be finite with a norm of at most " + number(limits.max_body_rate_rad_s) +
                   " rad/s");
  const auto& q = s.orientation();
  if (!std::isfinite(q.w()) || !std::isfinite(q.x()) || !std::isfinite(q.y()) || !std::isfinite(q.z()))
    return invalid("state.orientation must be finite");
  const double n = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  if (std::abs(n - 1.0) > limits.quaternion_norm_tolerance)
    return invalid("state.orientation must be a unit quaternion (norm " + number(n) + ")");
  if (s.has_command_latency_s() &&
      !(std::isfinite(s.command_latency_s()) && s.command_latency_s() >= 0.0 && s.command_latency_s() <= 10.0))
    return invalid("state.command_latency_s must be in [0, 10] s");
  *out = wire::fromProto(s);
  out->orientation = core::normalized(out->orientation);
  return grpc::Status::OK;
}

grpc::Status checkStateIntegrable(const core::State& x, float step_s) {
  // RK4 over a prediction step turns the body through |w| step_s; past about 2.8 rad its error
  // grows each step instead of shrinking, and the rollouts from such a state are not finite (an
  // x500 measured spinning at 75 rad/s about z with steps of 0.1 s ended INTERNAL).
  const float turn = core::norm(x.body_rate) * step_s;
  if (turn <= kMaxTurnPerStepRad) return grpc::Status::OK;
  return invalid(
      "state.body_rate_rad_s: " + number(core::norm(x.body_rate)) + " rad/s turns the body " + number(turn) +
      " rad in a prediction step of " + number(step_s) + " s, past the " + number(kMaxTurnPerStepRad) +
      " rad the rollouts integrate; a state estimate this far off ends the session (lower step_s to fly it)");
}

grpc::Status parseSessionUpdate(const v1::SessionUpdate& update, const ControlTask& current, int passed,
                                const core::MppiSettings& settings, const RequestLimits& limits, ParsedUpdate* out) {
  *out = {};
  std::vector<core::Vec3> waypoints;
  grpc::Status st = parseWaypoints(update, "update", limits, &waypoints);
  if (!st.ok()) return st;
  switch (update.waypoint_change()) {
    case v1::SessionUpdate::WAYPOINT_CHANGE_KEEP:
      if (!waypoints.empty())
        return invalid("update.waypoints_m: given with waypoint_change KEEP (REPLACE or APPEND them)");
      break;
    case v1::SessionUpdate::WAYPOINT_CHANGE_REPLACE:
      if (waypoints.empty())
        return invalid("update.waypoints_m must not be empty to REPLACE the waypoints still to fly");
      out->remaining_waypoints = std::move(waypoints);
      break;
    case v1::SessionUpdate::WAYPOINT_CHANGE_APPEND: {
      if (waypoints.empty()) return invalid("update.waypoints_m must not be empty to APPEND");
      std::vector<core::Vec3> remaining(current.waypoints.begin() + passed, current.waypoints.end());
      remaining.insert(remaining.end(), waypoints.begin(), waypoints.end());
      out->remaining_waypoints = std::move(remaining);
      break;
    }
    default:
      return invalid("update.waypoint_change: unknown value " + std::to_string(update.waypoint_change()));
  }
  if (out->remaining_waypoints && passed + static_cast<int>(out->remaining_waypoints->size()) > limits.max_waypoints)
    return invalid("update.waypoints_m: the session would have more than " + std::to_string(limits.max_waypoints) +
                   " waypoints");
  const int obstacle_count = update.obstacles_size() + update.sphere_obstacles_size() + update.box_obstacles_size();
  if (update.replace_obstacles()) {
    std::vector<core::Obstacle> obstacles;
    st = parseObstacles(update, "update", limits, &obstacles);
    if (!st.ok()) return st;
    out->obstacles = std::move(obstacles);
  } else if (obstacle_count > 0) {
    return invalid("update.obstacles: given without replace_obstacles (the new set replaces the old)");
  }
  if (update.has_reference_speed_m_s()) {
    core::MppiSettings s = settings;
    s.reference_speed_m_s = static_cast<float>(update.reference_speed_m_s());
    if (!std::isfinite(update.reference_speed_m_s())) return invalid("update.reference_speed_m_s must be finite");
    // The field is the update's own, not a setting of it ("update.settings.reference_speed_m_s").
    if (std::string error = core::validateSettings(s); !error.empty()) {
      const std::string setting = "settings.reference_speed_m_s";
      if (error.rfind(setting, 0) == 0) error = "reference_speed_m_s" + error.substr(setting.size());
      return invalid("update." + error);
    }
    out->reference_speed_m_s = s.reference_speed_m_s;
  }
  return grpc::Status::OK;
}

}  // namespace mppi::service
