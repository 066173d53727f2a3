#pragma once
// Many fleet drones in one process without a thread each: every drone is a gRPC callback
// reactor (its stream's reads and writes complete on gRPC's own threads) and one pacer thread
// sends each drone's next state when it is due (100 Hz from a random phase). A drone per thread
// (flyFleetDrone) costs two threads and three context switches a step; at a hundred drones a
// core the load generator, not the server, set the latency (docs/fleet.md).
#include <memory>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "sim_client/fleet_drone.hpp"

namespace mppi::sim {

/// Flies drones `indices` (paced, `base` for the rest of the options) over `channels`, drone i
/// on channel i mod size, and returns their results in the order of `indices`.
std::vector<FleetDroneResult> flyFleetDronesPaced(const std::vector<std::shared_ptr<grpc::Channel>>& channels,
                                                  const std::vector<int>& indices, const FleetDroneOptions& base);

}  // namespace mppi::sim
