#pragma once
// Controller settings that come with a drone preset: a preset flies with its own settings unless
// the session sets them (the server's defaults are tuned for the thesis's agile drone, whose
// preset changes nothing). A session's settings override its preset's, which override the server's.
#include <string>
#include <string_view>
#include <vector>

#include "core/mppi_settings.hpp"

namespace mppi::core {

/// Overwrites the fields that `preset` tunes for itself; false when it tunes none.
bool applyPresetSettings(const std::string& preset, MppiSettings* settings);

/// The tolerance a course flight for drone model `model` is solved with by default: the share of
/// d_w (core/waypoint_cost.hpp) of the model's preset of the same name, or of the defaults'.
float defaultCourseTolerance(const std::string& model);

/// The mrs-x500 preset's settings: Table 5.7 with a 3 m leash and the last input repeated into
/// the nominal's tail (docs/realistic-plant.md, x500 sweep).
void applyMrsX500Defaults(MppiSettings* settings);

/// Thesis Table 5.7: the MPPI settings of the MRS x500 flights (thesis 5.3): K 512, N 15 in steps
/// of 0.1 s updated every 0.01 s (the interpolation scheme), lambda 1e-3, Sigma diag(1.7, 0.4,
/// 0.4, 0.2), R, R_Delta, c_p^ref 100 (position only), c_w 10000, d_w 1 m, c_p^w 100.
void applyThesisTable57(MppiSettings* settings);

/// The mrs-x500 preset tuned to hold a timed linear reference close (thesis Table 5.8's flights):
/// lambda 1, N 8, Sigma doubled, K 2048, no leash (docs/realistic-plant.md, 2026-12-24).
void applyX500CloseTracking(MppiSettings* settings);

/// A complete set of settings by name: "thesis-table52" (5.2, the simulated drone) and
/// "thesis-table57" (5.3, the x500) for comparing with the thesis, and "x500-close-tracking" (the
/// x500 preset tuned for Table 5.8's reference). Clients send every setting of one.
struct NamedSettings {
  const char* name;
  const char* doc;
  MppiSettings (*make)();
};
const std::vector<NamedSettings>& namedSettingsPresets();
/// Nullptr when there is none of that name.
const NamedSettings* findNamedSettings(std::string_view name);

}  // namespace mppi::core
