#pragma once
// Controller settings that come with a drone preset: a preset flies with its own settings unless
// the session sets them (the server's defaults are tuned for the thesis's agile drone, whose
// preset changes nothing). A session's settings override its preset's, which override the server's.
#include <string>

#include "core/mppi_settings.hpp"

namespace mppi::core {

/// Overwrites the fields that `preset` tunes for itself; false when it tunes none.
bool applyPresetSettings(const std::string& preset, MppiSettings* settings);

/// Thesis Table 5.7: the MPPI settings of the MRS x500 flights (thesis 5.3): K 512, N 15 in steps
/// of 0.1 s updated every 0.01 s (the interpolation scheme), lambda 1e-3, Sigma diag(1.7, 0.4,
/// 0.4, 0.2), R, R_Delta, c_p^ref 100 (position only), c_w 10000, d_w 1 m, c_p^w 100.
void applyThesisTable57(MppiSettings* settings);

}  // namespace mppi::core
