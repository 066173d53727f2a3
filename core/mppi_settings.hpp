#pragma once
// Controller settings with the thesis defaults (Table 5.2), and the one description of every
// setting (name, symbol, unit, valid range, meaning) that validation, the README table, the
// proto apply/echo (proto/wire), GetCapabilities and the command-line flags are driven from.
// Adding a setting is one field here plus one row in settingSpecs() (mppi_settings.cpp) and the
// proto field of the same name; a test checks that every row has its proto field.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/rollout.hpp"

namespace mppi::core {

/// What the rollouts track (thesis 5.3 and 4.2-4.3).
enum class ReferenceKind : int {
  kLinear = 0,     ///< straight lines between the waypoints at reference_speed_m_s
  kPrimitive = 1,  ///< time-optimal motion primitives from the database, linear as the fallback
};
/// How the tail of the nominal sequence is filled after a shift (Alg. 2 line 17).
enum class InputInit : int {
  kPrimitive = 0,   ///< the primitive's stored inputs at the matching time (Table 5.3)
  kRepeatLast = 1,  ///< the last input again (Table 5.5; always so along the linear reference)
};

/// Delay compensation (thesis 5.4): optimise from the state the drone will be in when the command
/// takes effect, predicted over the session's measured latency.
enum class DelayCompensation : int {
  kOff = 0,
  kPredict = 1,
};

struct MppiSettings {
  int rollouts = 512;                  ///< K
  /// N and Delta t: 20 steps of 0.02 s. The thesis's 20 x 0.01 s (0.2 s) is shorter than the
  /// time the drone needs to brake, and flights on the linear reference overshot (docs/tuning.md);
  /// 40 x 0.01 s flew, but the same 0.4 s in 20 steps of 0.02 s flies faster laps with both
  /// references (primitive 1.36x -> 1.24x the time-optimal lap, linear 1.47x -> 1.44x: 10 runs
  /// per evaluation track, docs/experiments.md) at half the cost per iteration.
  int horizon_steps = 20;
  /// Half width m of the Savitzky-Golay smoothing of the nominal after each update (window
  /// 2m + 1 steps, the applied inputs before it included); 0: none, the thesis's Alg. 2.
  int input_smoothing_half_width = 0;
  float step_s = 0.02f;                ///< Delta t of the prediction
  /// Time between two iterations (the client's state rate). When it differs from step_s the
  /// nominal sequence is shifted by control_period_s / step_s steps with linear interpolation
  /// (thesis 5.3), so a long horizon costs no extra steps.
  float control_period_s = 0.01f;
  /// Temperature of Eq. 2.7. 10, not the thesis's 1e-5: with these costs 1e-5 gives the single
  /// best rollout all the weight; at 10 several share it and the plan is smoother (primitive
  /// laps 2 % faster, linear unchanged: docs/primitive-reference.md, second and third sweeps).
  float lambda = 10.0f;
  Control noise_variance{4.0f, {3.5f, 3.5f, 1.5f}};  ///< diag(Sigma), Eq. 2.5
  CostWeights costs;                   ///< Eq. 4.2-4.8, 5.1
  float reference_speed_m_s = 6.0f;    ///< speed of the linear waypoint reference (thesis 5.3)
  /// How far the reference may run ahead of the drone's projection on the path; the thesis's
  /// reference is purely time-indexed and leaves a drone that fell behind for good. 2.25 m since
  /// the primitive lag share (docs/primitive-reference.md, "Contouring"); linear flies the same.
  float reference_max_lead_m = 2.25f;
  /// The linear reference's acceleration limit at the start, the corners and the end; 0: the
  /// thesis's one speed throughout, which no drone can follow at a corner.
  float reference_max_accel_m_s2 = 0.0f;
  /// The thesis's own timing of its linear reference (5.3, Table 5.8: n_steps steps per waypoint
  /// pair at 100 Hz): > 0, every leg takes this long, so a short leg is flown slower than a long
  /// one; 0: every leg at reference_speed_m_s.
  float reference_pair_time_s = 0.0f;
  /// > 0: where the mission was prepared (PrepareMission solves its whole course time-optimally,
  /// db/course_flight.hpp), the drone flies that flight by its clock, this many times slower than
  /// solved, and the primitives only after a missed waypoint; 0: the primitives of Alg. 6 only.
  /// With reference = primitive (server/mppi/course_flight_reference.hpp).
  float course_flight_time_scale = 0.0f;
  std::uint64_t seed = 1;              ///< noise seed: same seed, same flight
  /// Motion primitives (thesis 4.2-4.3), the linear reference where the database has none: they
  /// fly the evaluation tracks in 1.22x the time-optimal lap against linear's 1.44x (run 5,
  /// docs/experiments.md).
  ReferenceKind reference = ReferenceKind::kPrimitive;
  InputInit input_init = InputInit::kPrimitive;
  DelayCompensation delay_compensation = DelayCompensation::kOff;
};

/// The thesis's own Table 5.2 values (with the linear reference of 5.3), for comparisons.
MppiSettings thesisTable52Settings();

enum class SettingKind { kInteger, kReal, kDiagonal, kSeed, kChoice };

/// One setting, declared once. Exactly the accessor that matches `kind` is set. Ranges are
/// physical: they keep every cost and every state of a rollout finite in float (a weight of
/// 1e38 passed "finite and >= 0" and turned the commands into NaN), and they bound the work.
struct SettingSpec {
  const char* name;    ///< field of mppi.v1.ControllerSettings and the README table
  const char* symbol;  ///< the thesis's symbol, "" when it has none
  const char* unit;    ///< SI unit, "" when dimensionless
  const char* doc;
  SettingKind kind;
  double min, max;     ///< valid range of the value (of every entry of a diagonal)
  bool min_exclusive;  ///< (min, max] instead of [min, max]
  int* (*integer)(MppiSettings&) = nullptr;
  float* (*real)(MppiSettings&) = nullptr;
  Control* (*diagonal)(MppiSettings&) = nullptr;
  std::uint64_t* (*seed)(MppiSettings&) = nullptr;
  /// kChoice: the names of the values (index = value), and the value as an index.
  std::vector<const char*> choices = {};
  int (*get_choice)(const MppiSettings&) = nullptr;
  void (*set_choice)(MppiSettings&, int) = nullptr;
};

/// Every setting, in the order of the README table.
const std::vector<SettingSpec>& settingSpecs();
/// Nullptr when there is no setting of that name.
const SettingSpec* findSetting(std::string_view name);
/// The range of a setting (for capabilities and flags); throws std::out_of_range for a bad name.
const SettingSpec& settingSpec(std::string_view name);

/// Empty when valid, else a message naming the field (e.g. "settings.rollouts must be ...").
/// The smallest course_flight_time_scale other than 0: faster than solved is faster than
/// time-optimal (and a scale near 0 overflows the reference's velocities).
constexpr float kMinCourseFlightTimeScale = 1.0f;

std::string validateSettings(const MppiSettings& s);
/// How long a command planned with `s` may be applied (Command.valid_for_s): five steps of the
/// plan, or all of it when shorter, yet never less than two control periods. A bound shorter than
/// the period (the fuzzer's period 0.3 s with 0.02 s steps gave 0.1 s) made a client fail safe
/// between every two commands; two periods leave room for one late command.
double commandValidForS(const MppiSettings& s);
/// The value as the README shows it ("512", "diag(4, 3.5, 3.5, 1.5)").
std::string formatSetting(const MppiSettings& s, const SettingSpec& spec);
/// The markdown parameter table of the README.
std::string settingsMarkdownTable(const MppiSettings& s);

}  // namespace mppi::core
