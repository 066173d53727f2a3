#pragma once
// proto <-> core: the one place that knows how the wire types map onto the model's types.
// No validation here (the service validates at its boundary); conversions are plain casts, so
// clients, tools and benches that must not link server code use the same mapping as the server.
#include <string>
#include <vector>

#include "core/drone_model.hpp"
#include "core/mppi_settings.hpp"
#include "core/obstacle_cost.hpp"
#include "core/state.hpp"
#include "mppi/v1/control.pb.h"
#include "mppi/v1/primitives.pb.h"

namespace mppi::wire {

core::Vec3 fromProto(const v1::Vector3& v);
void toProto(core::Vec3 v, v1::Vector3* out);
core::Quat fromProto(const v1::Quaternion& q);
void toProto(const core::Quat& q, v1::Quaternion* out);

/// The physical state only; sequence and stamp stay as they are.
core::State fromProto(const v1::DroneState& s);
void toProto(const core::State& s, v1::DroneState* out);
/// A state message as a client sends it.
v1::DroneState stateMessage(const core::State& s, std::uint64_t sequence, std::int64_t stamp_ns);

/// gravity_m_s2 = 0 on the wire means the default (9.81).
core::DroneParameters fromProto(const v1::DroneModel& m);
void toProto(const core::DroneParameters& p, v1::DroneModel* out);

/// z_min_m = z_max_m = 0 on the wire means unbounded in z.
core::Obstacle fromProto(const v1::CylinderObstacle& o);
core::Obstacle fromProto(const v1::SphereObstacle& o);
core::Obstacle fromProto(const v1::BoxObstacle& o);
/// Appends `o` to the config's list of its shape (obstacles, sphere_obstacles, box_obstacles).
void addObstacle(const core::Obstacle& o, v1::SessionConfig* out);
void addObstacle(const core::Obstacle& o, v1::PrepareMissionRequest* out);

/// The (collective thrust, body rates) a command carries.
core::Control commandControl(const v1::Command& c);
void setCommandControl(const core::Control& u, v1::Command* out);

/// Every setting, driven by core::settingSpecs(): scalars into the optional field of the same
/// name, diagonals into a ControlDiagonal.
void toProto(const core::MppiSettings& s, v1::ControllerSettings* out);
/// Only the named settings (a client's overrides); throws std::invalid_argument for a bad name.
void toProto(const core::MppiSettings& s, const std::vector<std::string>& names, v1::ControllerSettings* out);
/// Overrides the settings whose fields are present; unset fields keep what `s` holds.
void applyProto(const v1::ControllerSettings& in, core::MppiSettings* s);
/// Settings of core::settingSpecs() without a field of the right type in ControllerSettings
/// (empty when the proto is in step with the table; a test keeps it so).
std::vector<std::string> settingsMissingFromProto();

}  // namespace mppi::wire
