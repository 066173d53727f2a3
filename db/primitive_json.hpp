#pragma once
// The import/export file format of mppi-db (JSON):
// {
//   "format": "mppi-primitives", "version": 1,
//   "primitives": [{
//     "model": "thesis-sim",
//     "waypoints": [[x,y,z], [x,y,z], [x,y,z]],      // w1, w2, w3 (any frame; moved with the states)
//     "time_step_s": 0.01,                           // or "times_s": [t0, t1, ...] for any spacing
//     "states": [[px,py,pz, qw,qx,qy,qz, vx,vy,vz, wx,wy,wz], ...],
//     "rotor_thrusts_n": [[T1,T2,T3,T4], ...],       // and/or
//     "controls": [[F_t, wx, wy, wz], ...],          // collective thrust [N], desired rates [rad/s]
//     "provenance": {"solver": "...", "tolerance_m": 0.3, "seed": 7, "compute_time_s": 0.2}
//   }, ...]
// }
// Export writes the stored (resampled, moved, completed) form, which imports again unchanged.
#include <string>
#include <vector>

#include "db/primitive_store.hpp"

namespace mppi::db {

/// Throws std::runtime_error naming the primitive and field for malformed input.
std::vector<RawPrimitive> readPrimitivesJson(const std::string& path);
/// The same from text; `name` stands for the file in messages.
std::vector<RawPrimitive> parsePrimitivesJson(const std::string& text, const std::string& name);
void writePrimitivesJson(const std::vector<Primitive>& primitives, const std::string& path);
/// Unimported primitives: with their sample times ("times_s") when they have them.
void writePrimitivesJson(const std::vector<RawPrimitive>& primitives, const std::string& path);

}  // namespace mppi::db
