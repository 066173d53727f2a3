#pragma once
// The files the project ships under data/ (airframes, evaluation tracks) that a default names:
// mppi-experiment's tracks, the presets' airframes. A user who runs a tool from another folder
// than the checkout's root still gets them, so a default never fails for where it was typed.
#include <string>

namespace mppi::core {

/// The shipped data file `relative` (to data/, e.g. "airframes/mrs-x500.json"), looked up in
/// order under ./data (the working directory), under $MPPI_DATA_DIR, and under the data/ of the
/// checkout this build came from. Throws std::runtime_error naming every place it looked.
std::string shippedDataFile(const std::string& relative);

}  // namespace mppi::core
