#pragma once
// Ctrl-C (SIGINT) or SIGTERM during mppi-sim ends the flight in progress at its next step, so
// its CSV log ends on a whole row (killed mid-write, the last row was torn and mppi-plot failed
// on it). A second signal ends the process at once, as without this.
namespace mppi::sim {

/// Installs the handlers; for executables that fly one flight after another.
void stopOnSignals();
/// Whether a signal asked the flights to stop (false unless stopOnSignals() was called).
bool stopRequested();

}  // namespace mppi::sim
