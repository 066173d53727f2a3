#pragma once
// Alg. 4: the bins of the database are hollow cylinders around the start point, bin_xy by the
// horizontal distance and bin_z by the height (both relative to the start).
#include <cmath>

#include "core/vec_math.hpp"

namespace mppi::db {

struct BinParams {
  float alpha_xy_m = 0.5f;  ///< radial resolution
  float alpha_z_m = 0.5f;   ///< vertical resolution
  float z_min_m = -20.0f;   ///< lowest height of the data range (bin_z 0 starts here)
};

struct BinKey {
  int xy = 0;
  int z = 0;
  bool operator==(const BinKey& o) const { return xy == o.xy && z == o.z; }
};

/// Alg. 4 lines 3-4 for a point relative to the start.
inline BinKey binOf(const BinParams& b, core::Vec3 p) {
  const float d_xy = std::sqrt(p.x * p.x + p.y * p.y);
  return {static_cast<int>(std::floor(d_xy / b.alpha_xy_m)), static_cast<int>(std::floor((p.z - b.z_min_m) / b.alpha_z_m))};
}

}  // namespace mppi::db
