#include "db/trajopt/split_s_track.hpp"

namespace mppi::trajopt {

TimeOptimalProblem splitSProblem() {
  TimeOptimalProblem p;
  p.drone = *core::findDronePreset("thesis-sim");
  p.drone.gravity_m_s2 = 9.801f;
  p.drone.body_rate_z_max_rad_s = 3.0f;
  p.start.position = {-5.0, 4.5, 1.2};
  const Vec3d gates[7] = {{-1.1, -1.6, 3.6}, {9.2, 6.6, 1.0},  {9.2, -4.0, 1.2}, {-4.5, -6.0, 3.5},
                          {-4.5, -6.0, 0.8}, {4.75, -0.9, 1.2}, {-2.8, 6.8, 1.2}};
  for (int i = 0; i < 19; ++i) p.waypoints.push_back(gates[i % 7]);
  p.waypoints.push_back({4.75, -0.9, 1.2});
  p.tolerance_m = 0.3;
  p.end_velocity = Vec3d{0.0, 0.0, 0.0};
  return p;
}

}  // namespace mppi::trajopt
