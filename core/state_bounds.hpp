#pragma once
// What a drone state can physically be, shared by every door a state comes in through: the
// server's request checks (a client's state, waypoints, obstacles) and the primitive database's
// (an imported or hand-curated row). Finite but huge values (a body rate of 1e8 rad/s, a
// position of 1e39 m) otherwise overflow float inside the rollouts and come back as NaN commands.
namespace mppi::core {

/// A session flies a local frame: every coordinate within 10 km of its origin.
constexpr double kMaxAbsPositionM = 1e4;
/// Above what any multirotor reaches.
constexpr double kMaxSpeedMS = 100.0;
constexpr double kMaxBodyRateRadS = 100.0;

}  // namespace mppi::core
