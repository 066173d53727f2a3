#pragma once
// The per-drone data of one iteration, described once: which arrays a RolloutProblem points at
// (nominal, reference, rewarded waypoints, obstacles), their sizes, and where they sit in a
// drone's region (a header, then the arrays, every part 16-byte aligned). The CUDA runner packs
// problems with it and sizes its buffers with it; the kernel binds the problem's pointers with
// it; the session's shape that memory is reserved for is stated in the same terms.
#include <cstring>

#include "core/host_device.hpp"
#include "core/rollout.hpp"

namespace mppi {

/// The sizes of a problem's arrays.
struct ProblemDims {
  int horizon_steps = 0;  ///< N: nominal and reference entries
  int waypoints = 0;      ///< waypoints that travel with the problem (at most kRewardedWaypoints)
  int obstacles = 0;
};

/// What a session needs room for: its rollouts and its problem's sizes.
struct SessionShape {
  int rollouts = 0;
  ProblemDims dims;
};

/// Only the waypoints that can still earn the Eq. 4.8 reward travel with a problem.
MPPI_HD int travellingWaypoints(int remaining) {
  return remaining < core::kRewardedWaypoints ? remaining : core::kRewardedWaypoints;
}

MPPI_HD ProblemDims problemDims(const core::RolloutProblem& p) {
  return {p.horizon_steps, travellingWaypoints(p.waypoint_count), p.obstacle_count};
}

MPPI_HD int align16(int bytes) { return (bytes + 15) & ~15; }

/// Byte offsets of the arrays from the start of the array block.
struct ProblemArrays {
  int nominal = 0, reference = 0, waypoints = 0, obstacles = 0, bytes = 0;
};

MPPI_HD ProblemArrays problemArrays(const ProblemDims& d) {
  ProblemArrays a;
  a.nominal = 0;
  a.reference = align16(a.nominal + static_cast<int>(sizeof(core::Control)) * d.horizon_steps);
  a.waypoints = align16(a.reference + static_cast<int>(sizeof(core::State)) * d.horizon_steps);
  a.obstacles = align16(a.waypoints + static_cast<int>(sizeof(core::Vec3)) * d.waypoints);
  a.bytes = align16(a.obstacles + static_cast<int>(sizeof(core::Obstacle)) * d.obstacles);
  return a;
}

/// A drone's region: `header_bytes` of header (the backend's own task record), then the arrays.
struct RegionLayout {
  int arrays_at = 0;  ///< offset of the array block
  ProblemArrays arrays;
  int bytes = 0;  ///< the whole region, a multiple of 16
};

MPPI_HD RegionLayout regionLayout(int header_bytes, const ProblemDims& d) {
  RegionLayout l;
  l.arrays_at = align16(header_bytes);
  l.arrays = problemArrays(d);
  l.bytes = l.arrays_at + l.arrays.bytes;
  return l;
}

/// Copies the problem's arrays into an array block laid out by `a` (host side).
inline void packProblemArrays(const core::RolloutProblem& p, const ProblemArrays& a, unsigned char* block) {
  const ProblemDims d = problemDims(p);
  std::memcpy(block + a.nominal, p.nominal, sizeof(core::Control) * d.horizon_steps);
  std::memcpy(block + a.reference, p.reference, sizeof(core::State) * d.horizon_steps);
  if (d.waypoints > 0) std::memcpy(block + a.waypoints, p.waypoints, sizeof(core::Vec3) * d.waypoints);
  if (d.obstacles > 0) std::memcpy(block + a.obstacles, p.obstacles, sizeof(core::Obstacle) * d.obstacles);
}

/// Points the problem's arrays into an array block laid out by `a` (host or device memory).
MPPI_HD void bindProblemArrays(core::RolloutProblem& p, const ProblemArrays& a, const unsigned char* block) {
  p.nominal = reinterpret_cast<const core::Control*>(block + a.nominal);
  p.reference = reinterpret_cast<const core::State*>(block + a.reference);
  p.waypoints = reinterpret_cast<const core::Vec3*>(block + a.waypoints);
  p.obstacles = reinterpret_cast<const core::Obstacle*>(block + a.obstacles);
}

}  // namespace mppi
