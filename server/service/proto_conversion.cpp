#include "server/service/proto_conversion.hpp"

#include <cmath>

namespace mppi::service {
namespace {

grpc::Status invalid(const std::string& message) {
  return {grpc::StatusCode::INVALID_ARGUMENT, message};
}

bool finite(const v1::Vector3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

core::Vec3 toVec3(const v1::Vector3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
void setVec3(core::Vec3 v, v1::Vector3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

/// Overrides a diagonal when the message is present; every entry must be finite.
bool applyDiagonal(bool present, const v1::ControlDiagonal& d, core::Control* out) {
  if (!present) return true;
  if (!std::isfinite(d.thrust()) || !std::isfinite(d.body_rate_x()) || !std::isfinite(d.body_rate_y()) ||
      !std::isfinite(d.body_rate_z()))
    return false;
  *out = {static_cast<float>(d.thrust()),
          {static_cast<float>(d.body_rate_x()), static_cast<float>(d.body_rate_y()),
           static_cast<float>(d.body_rate_z())}};
  return true;
}
void setDiagonal(const core::Control& c, v1::ControlDiagonal* out) {
  out->set_thrust(c.thrust);
  out->set_body_rate_x(c.body_rate.x);
  out->set_body_rate_y(c.body_rate.y);
  out->set_body_rate_z(c.body_rate.z);
}

grpc::Status applySettings(const v1::ControllerSettings& in, MppiSettings* s) {
  // Range checks happen once, in validateSettings; here only the non-finite values that a
  // float cast would hide and the presence rules.
  auto real = [](double v, float* target) {
    *target = static_cast<float>(v);
    return std::isfinite(v);
  };
  if (in.has_rollouts()) s->rollouts = in.rollouts();
  if (in.has_horizon_steps()) s->horizon = in.horizon_steps();
  if (in.has_step_s() && !real(in.step_s(), &s->step_s)) return invalid("settings.step_s must be finite");
  if (in.has_lambda() && !real(in.lambda(), &s->lambda)) return invalid("settings.lambda must be finite");
  if (!applyDiagonal(in.has_noise_variance(), in.noise_variance(), &s->noise_variance))
    return invalid("settings.noise_variance must be finite");
  if (!applyDiagonal(in.has_input_weight(), in.input_weight(), &s->costs.input.r))
    return invalid("settings.input_weight must be finite");
  if (!applyDiagonal(in.has_input_change_weight(), in.input_change_weight(), &s->costs.input.r_delta))
    return invalid("settings.input_change_weight must be finite");
  auto& t = s->costs.tracking;
  if (in.has_tracking_position_weight() && !real(in.tracking_position_weight(), &t.position))
    return invalid("settings.tracking_position_weight must be finite");
  if (in.has_tracking_orientation_weight() && !real(in.tracking_orientation_weight(), &t.orientation))
    return invalid("settings.tracking_orientation_weight must be finite");
  if (in.has_tracking_velocity_weight() && !real(in.tracking_velocity_weight(), &t.velocity))
    return invalid("settings.tracking_velocity_weight must be finite");
  if (in.has_tracking_body_rate_weight() && !real(in.tracking_body_rate_weight(), &t.body_rate))
    return invalid("settings.tracking_body_rate_weight must be finite");
  if (in.has_waypoint_reward() && !real(in.waypoint_reward(), &s->costs.waypoint.reward))
    return invalid("settings.waypoint_reward must be finite");
  if (in.has_waypoint_radius_m() && !real(in.waypoint_radius_m(), &s->costs.waypoint.radius_m))
    return invalid("settings.waypoint_radius_m must be finite");
  if (in.has_collision_cost() && !real(in.collision_cost(), &s->costs.obstacle.collision_cost))
    return invalid("settings.collision_cost must be finite");
  if (in.has_obstacle_clearance_m() && !real(in.obstacle_clearance_m(), &s->costs.obstacle.clearance_m))
    return invalid("settings.obstacle_clearance_m must be finite");
  if (in.has_reference_speed_m_s() && !real(in.reference_speed_m_s(), &s->reference_speed_m_s))
    return invalid("settings.reference_speed_m_s must be finite");
  if (in.has_reference_max_lead_m() && !real(in.reference_max_lead_m(), &s->reference_max_lead_m))
    return invalid("settings.reference_max_lead_m must be finite");
  if (in.has_seed()) s->seed = in.seed();
  const std::string error = validateSettings(*s);
  if (!error.empty()) return invalid(error);
  return grpc::Status::OK;
}

grpc::Status parseDrone(const v1::SessionConfig& config, core::DroneParameters* out) {
  switch (config.drone_case()) {
    case v1::SessionConfig::kPreset: {
      const auto preset = core::findDronePreset(config.preset());
      if (!preset) return invalid("config.preset: unknown drone preset '" + config.preset() + "'");
      *out = *preset;
      return grpc::Status::OK;
    }
    case v1::SessionConfig::kModel: {
      const auto& m = config.model();
      if (!finite(m.inertia_kg_m2())) return invalid("config.model.inertia_kg_m2 must be finite");
      core::DroneParameters p;
      p.name = m.name().empty() ? "custom" : m.name();
      p.mass_kg = static_cast<float>(m.mass_kg());
      p.arm_length_m = static_cast<float>(m.arm_length_m());
      p.torque_constant_m = static_cast<float>(m.torque_constant_m());
      p.inertia_kg_m2 = toVec3(m.inertia_kg_m2());
      p.rotor_thrust_min_n = static_cast<float>(m.rotor_thrust_min_n());
      p.rotor_thrust_max_n = static_cast<float>(m.rotor_thrust_max_n());
      p.body_rate_xy_max_rad_s = static_cast<float>(m.body_rate_xy_max_rad_s());
      p.body_rate_z_max_rad_s = static_cast<float>(m.body_rate_z_max_rad_s());
      if (m.gravity_m_s2() != 0.0) p.gravity_m_s2 = static_cast<float>(m.gravity_m_s2());
      const std::string error = core::validateDroneParameters(p);
      if (!error.empty()) return invalid("config.model." + error);
      *out = p;
      return grpc::Status::OK;
    }
    default:
      return invalid("config.drone: set either preset or model");
  }
}

}  // namespace

grpc::Status parseSessionConfig(const v1::SessionConfig& config, const MppiSettings& defaults,
                                const RequestLimits& limits, ParsedSession* out) {
  grpc::Status st = parseDrone(config, &out->drone);
  if (!st.ok()) return st;
  out->settings = defaults;
  st = applySettings(config.settings(), &out->settings);
  if (!st.ok()) return st;
  if (config.waypoints_m_size() == 0) return invalid("config.waypoints_m must not be empty");
  if (config.waypoints_m_size() > limits.max_waypoints)
    return invalid("config.waypoints_m: at most " + std::to_string(limits.max_waypoints) + " waypoints");
  out->task = {};
  for (int i = 0; i < config.waypoints_m_size(); ++i) {
    if (!finite(config.waypoints_m(i)))
      return invalid("config.waypoints_m[" + std::to_string(i) + "] must be finite");
    out->task.waypoints.push_back(toVec3(config.waypoints_m(i)));
  }
  if (config.obstacles_size() > limits.max_obstacles)
    return invalid("config.obstacles: at most " + std::to_string(limits.max_obstacles) + " obstacles");
  for (int i = 0; i < config.obstacles_size(); ++i) {
    const auto& o = config.obstacles(i);
    const std::string field = "config.obstacles[" + std::to_string(i) + "]";
    if (!std::isfinite(o.center_x_m()) || !std::isfinite(o.center_y_m()) || !std::isfinite(o.radius_m()) ||
        !std::isfinite(o.z_min_m()) || !std::isfinite(o.z_max_m()))
      return invalid(field + " must be finite");
    if (o.radius_m() <= 0.0) return invalid(field + ".radius_m must be > 0");
    if (o.z_max_m() < o.z_min_m()) return invalid(field + ".z_max_m must be >= z_min_m");
    core::Cylinder c;
    c.center_x = static_cast<float>(o.center_x_m());
    c.center_y = static_cast<float>(o.center_y_m());
    c.radius = static_cast<float>(o.radius_m());
    if (o.z_min_m() != 0.0 || o.z_max_m() != 0.0) {
      c.z_min = static_cast<float>(o.z_min_m());
      c.z_max = static_cast<float>(o.z_max_m());
    }
    out->task.obstacles.push_back(c);
  }
  out->backend = config.backend().empty() ? "auto" : config.backend();
  return grpc::Status::OK;
}

grpc::Status parseDroneState(const v1::DroneState& s, const RequestLimits& limits, core::State* out) {
  if (!s.has_position_m() || !s.has_orientation() || !s.has_velocity_m_s() || !s.has_body_rate_rad_s())
    return invalid("state: position_m, orientation, velocity_m_s and body_rate_rad_s are required");
  if (!finite(s.position_m())) return invalid("state.position_m must be finite");
  if (!finite(s.velocity_m_s())) return invalid("state.velocity_m_s must be finite");
  if (!finite(s.body_rate_rad_s())) return invalid("state.body_rate_rad_s must be finite");
  const auto& q = s.orientation();
  if (!std::isfinite(q.w()) || !std::isfinite(q.x()) || !std::isfinite(q.y()) || !std::isfinite(q.z()))
    return invalid("state.orientation must be finite");
  const double n = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  if (std::abs(n - 1.0) > limits.quaternion_norm_tolerance)
    return invalid("state.orientation must be a unit quaternion (norm " + std::to_string(n) + ")");
  *out = fromProto(s);
  out->orientation = core::normalized(out->orientation);
  return grpc::Status::OK;
}

core::State fromProto(const v1::DroneState& s) {
  core::State x;
  x.position = toVec3(s.position_m());
  const auto& q = s.orientation();
  x.orientation = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
                   static_cast<float>(q.z())};
  x.velocity = toVec3(s.velocity_m_s());
  x.body_rate = toVec3(s.body_rate_rad_s());
  return x;
}

void toProto(const core::State& s, v1::DroneState* out) {
  setVec3(s.position, out->mutable_position_m());
  auto* q = out->mutable_orientation();
  q->set_w(s.orientation.w);
  q->set_x(s.orientation.x);
  q->set_y(s.orientation.y);
  q->set_z(s.orientation.z);
  setVec3(s.velocity, out->mutable_velocity_m_s());
  setVec3(s.body_rate, out->mutable_body_rate_rad_s());
}

void toProto(const core::DroneParameters& p, v1::DroneModel* out) {
  out->set_name(p.name);
  out->set_mass_kg(p.mass_kg);
  out->set_arm_length_m(p.arm_length_m);
  out->set_torque_constant_m(p.torque_constant_m);
  setVec3(p.inertia_kg_m2, out->mutable_inertia_kg_m2());
  out->set_rotor_thrust_min_n(p.rotor_thrust_min_n);
  out->set_rotor_thrust_max_n(p.rotor_thrust_max_n);
  out->set_body_rate_xy_max_rad_s(p.body_rate_xy_max_rad_s);
  out->set_body_rate_z_max_rad_s(p.body_rate_z_max_rad_s);
  out->set_gravity_m_s2(p.gravity_m_s2);
}

void toProto(const MppiSettings& s, v1::ControllerSettings* out) {
  out->set_rollouts(s.rollouts);
  out->set_horizon_steps(s.horizon);
  out->set_step_s(s.step_s);
  out->set_lambda(s.lambda);
  setDiagonal(s.noise_variance, out->mutable_noise_variance());
  setDiagonal(s.costs.input.r, out->mutable_input_weight());
  setDiagonal(s.costs.input.r_delta, out->mutable_input_change_weight());
  out->set_tracking_position_weight(s.costs.tracking.position);
  out->set_tracking_orientation_weight(s.costs.tracking.orientation);
  out->set_tracking_velocity_weight(s.costs.tracking.velocity);
  out->set_tracking_body_rate_weight(s.costs.tracking.body_rate);
  out->set_waypoint_reward(s.costs.waypoint.reward);
  out->set_waypoint_radius_m(s.costs.waypoint.radius_m);
  out->set_collision_cost(s.costs.obstacle.collision_cost);
  out->set_obstacle_clearance_m(s.costs.obstacle.clearance_m);
  out->set_reference_speed_m_s(s.reference_speed_m_s);
  out->set_reference_max_lead_m(s.reference_max_lead_m);
  out->set_seed(s.seed);
}

}  // namespace mppi::service
