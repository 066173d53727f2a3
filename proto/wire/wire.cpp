#include "proto/wire/wire.hpp"

#include <cmath>

namespace mppi::wire {

core::Vec3 fromProto(const v1::Vector3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
void toProto(core::Vec3 v, v1::Vector3* out) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

core::Quat fromProto(const v1::Quaternion& q) {
  return {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
}
void toProto(const core::Quat& q, v1::Quaternion* out) {
  out->set_w(q.w);
  out->set_x(q.x);
  out->set_y(q.y);
  out->set_z(q.z);
}

core::State fromProto(const v1::DroneState& s) {
  core::State x;
  x.position = fromProto(s.position_m());
  x.orientation = fromProto(s.orientation());
  x.velocity = fromProto(s.velocity_m_s());
  x.body_rate = fromProto(s.body_rate_rad_s());
  return x;
}
void toProto(const core::State& s, v1::DroneState* out) {
  toProto(s.position, out->mutable_position_m());
  toProto(s.orientation, out->mutable_orientation());
  toProto(s.velocity, out->mutable_velocity_m_s());
  toProto(s.body_rate, out->mutable_body_rate_rad_s());
}
v1::DroneState stateMessage(const core::State& s, std::uint64_t sequence, std::int64_t stamp_ns) {
  v1::DroneState out;
  out.set_sequence(sequence);
  out.set_stamp_ns(stamp_ns);
  toProto(s, &out);
  return out;
}

core::DroneParameters fromProto(const v1::DroneModel& m) {
  core::DroneParameters p;
  p.name = m.name();
  p.mass_kg = static_cast<float>(m.mass_kg());
  p.arm_length_m = static_cast<float>(m.arm_length_m());
  p.torque_constant_m = static_cast<float>(m.torque_constant_m());
  p.inertia_kg_m2 = fromProto(m.inertia_kg_m2());
  p.rotor_thrust_min_n = static_cast<float>(m.rotor_thrust_min_n());
  p.rotor_thrust_max_n = static_cast<float>(m.rotor_thrust_max_n());
  p.body_rate_xy_max_rad_s = static_cast<float>(m.body_rate_xy_max_rad_s());
  p.body_rate_z_max_rad_s = static_cast<float>(m.body_rate_z_max_rad_s());
  if (m.gravity_m_s2() != 0.0) p.gravity_m_s2 = static_cast<float>(m.gravity_m_s2());
  return p;
}
void toProto(const core::DroneParameters& p, v1::DroneModel* out) {
  out->set_name(p.name);
  out->set_mass_kg(p.mass_kg);
  out->set_arm_length_m(p.arm_length_m);
  out->set_torque_constant_m(p.torque_constant_m);
  toProto(p.inertia_kg_m2, out->mutable_inertia_kg_m2());
  out->set_rotor_thrust_min_n(p.rotor_thrust_min_n);
  out->set_rotor_thrust_max_n(p.rotor_thrust_max_n);
  out->set_body_rate_xy_max_rad_s(p.body_rate_xy_max_rad_s);
  out->set_body_rate_z_max_rad_s(p.body_rate_z_max_rad_s);
  out->set_gravity_m_s2(p.gravity_m_s2);
}

core::Obstacle fromProto(const v1::CylinderObstacle& o) {
  core::Obstacle c = core::Obstacle::cylinder(static_cast<float>(o.center_x_m()), static_cast<float>(o.center_y_m()),
                                              static_cast<float>(o.radius_m()));
  if (o.z_min_m() != 0.0 || o.z_max_m() != 0.0) {
    c.z_min = static_cast<float>(o.z_min_m());
    c.z_max = static_cast<float>(o.z_max_m());
  }
  return c;
}
core::Obstacle fromProto(const v1::SphereObstacle& o) {
  return core::Obstacle::sphere(fromProto(o.center_m()), static_cast<float>(o.radius_m()));
}
core::Obstacle fromProto(const v1::BoxObstacle& o) {
  return core::Obstacle::box(fromProto(o.min_m()), fromProto(o.max_m()));
}

namespace {

/// Both messages that carry obstacles name their three lists alike.
template <class Message>
void addObstacleTo(const core::Obstacle& o, Message* out) {
  switch (o.shape) {
    case core::ObstacleShape::kCylinder: {
      v1::CylinderObstacle* c = out->add_obstacles();
      c->set_center_x_m(o.center.x);
      c->set_center_y_m(o.center.y);
      c->set_radius_m(o.radius);
      const core::Obstacle unbounded_z;
      const bool unbounded = o.z_min <= unbounded_z.z_min && o.z_max >= unbounded_z.z_max;
      c->set_z_min_m(unbounded ? 0.0 : o.z_min);
      c->set_z_max_m(unbounded ? 0.0 : o.z_max);
      return;
    }
    case core::ObstacleShape::kSphere: {
      v1::SphereObstacle* s = out->add_sphere_obstacles();
      toProto(o.center, s->mutable_center_m());
      s->set_radius_m(o.radius);
      return;
    }
    case core::ObstacleShape::kBox: {
      v1::BoxObstacle* b = out->add_box_obstacles();
      toProto(o.center - o.half_size, b->mutable_min_m());
      toProto(o.center + o.half_size, b->mutable_max_m());
      return;
    }
  }
}

}  // namespace

void addObstacle(const core::Obstacle& o, v1::SessionConfig* out) { addObstacleTo(o, out); }
void addObstacle(const core::Obstacle& o, v1::PrepareMissionRequest* out) { addObstacleTo(o, out); }

core::Control commandControl(const v1::Command& c) {
  return {static_cast<float>(c.collective_thrust_n()), fromProto(c.body_rate_rad_s())};
}
void setCommandControl(const core::Control& u, v1::Command* out) {
  out->set_collective_thrust_n(u.thrust);
  toProto(u.body_rate, out->mutable_body_rate_rad_s());
}

}  // namespace mppi::wire
