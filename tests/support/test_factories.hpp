#pragma once
// Shared factories for test objects.
#include "core/drone_model.hpp"
#include "core/state.hpp"

namespace mppi::test {

inline core::DroneModel thesisModel() { return core::makeDroneModel(*core::findDronePreset("thesis-sim")); }
inline core::DroneModel x500Model() { return core::makeDroneModel(*core::findDronePreset("mrs-x500")); }

inline core::State stateAt(core::Vec3 p) {
  core::State x;
  x.position = p;
  return x;
}

}  // namespace mppi::test
