#pragma once
// Thesis 4.2-4.3: the reference follows time-optimal motion primitives from the database. For
// the waypoint just passed, w_p, the primitive through (w_p, w_p+1, w_p+2) is tracked state by
// state (Eq. 4.3-4.4, with the c^pi weights), and the start state of the one through
// (w_p+1, w_p+2, w_p+3) is the Eq. 4.9 target, so that the drone reaches w_p+1 in the state the
// next primitive starts from. On passing w_p+1 that one takes over.
//
// Where the thesis leaves the clock open (docs/primitive-reference.md argues the choices):
// - A primitive's clock starts at the sample nearest the drone when it takes over, and runs at
//   the flight's pace, but never more than max_lead_m (in time at the primitive's local speed)
//   ahead of the sample nearest the drone: a drone that falls behind is pulled along the
//   primitive, not left behind by a reference that runs away (the linear reference's leash).
// - When no next primitive exists (the last two waypoints, or Alg. 6 found none) the current
//   primitive is kept while it still leads to the next waypoint (it runs to its w3): a stored
//   time-optimal flight through those very waypoints beats the thesis's straight lines. Only
//   when none leads there does the linear reference take over, from the drone's position.
// - The first leg (start to w_0) has no primitive through a passed waypoint: it is linear, with
//   the Eq. 4.9 pull towards the primitive that starts at w_0.
// - A retrieved primitive passes its w2 and w3 only as closely as the bins allow (Alg. 6 picks the
//   nearest, not an exact one: often a metre off). Its positions are bent onto the waypoints by a
//   correction that grows linearly in time from 0 at w1 to (w2 - p(j2)) at j2 and on to
//   (w3 - p(j3)) at j3, with its time derivative added to the velocities, so that a drone that
//   tracks the reference flies through the waypoints instead of a metre beside them.
// - Like the linear reference it waits at the next waypoint: the clock does not pass the sample
//   at that waypoint until the drone has passed it; the samples run on beyond it only by what is
//   left of max_lead_m, so a drone that missed it is pulled back instead of on. Unless the drone
//   is on course for it (its straight-line path passes within 0.2 m in the next 0.4 s): then the
//   samples run on and it passes at speed.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/mppi/linear_waypoint_reference.hpp"
#include "server/mppi/primitive_source.hpp"
#include "server/mppi/reference_trajectory.hpp"

namespace mppi {

class PrimitiveWaypointReference final : public ReferenceTrajectory {
 public:
  /// "On course" for the next waypoint (see above): the straight-line path within this time
  /// passes it closer than this (0.2 m: 0.1 and 0.35 were slower in the sweep).
  static constexpr float kOnCourseLookaheadS = 0.4f;
  static constexpr float kOnCourseMissM = 0.2f;

  /// `source` must outlive the reference. `speed_m_s`, `max_lead_m` and `linear_limits` pace the
  /// linear stretches (their start speed is the drone's there); `max_lead_m` also bounds the
  /// lead along a primitive.
  PrimitiveWaypointReference(const core::State& start, std::vector<core::Vec3> waypoints, const PrimitiveSource& source,
                             std::string model, float speed_m_s, float max_lead_m, SpeedLimits linear_limits = {});

  void holdAtWaypoint(int index) override { next_ = index; }
  void advance(const core::State& measured, float dt) override;
  void sample(float step, int count, core::State* out) const override;
  ReferenceStatus status() const override;
  core::StartStateTarget startStateTarget() const override;
  std::optional<core::Control> inputAhead(float ahead_s) const override;

  /// Seconds along the tracked primitive (0 on a linear stretch).
  float clock() const { return current_ ? current_->clock_s : 0.0f; }
  /// Primitives that Alg. 6 did not find (fallbacks), for logs.
  int missedQueries() const { return missed_queries_; }

 private:
  struct Tracked {
    PrimitiveMatch match;
    int first_waypoint = 0;  ///< the primitive runs through waypoints first..first+2
    float clock_s = 0.0f;
    int nearest = 0;         ///< sample nearest to the drone at the last advance
    float hold_s = 0.0f;     ///< the clock waits here (the next waypoint's sample)
    float sample_cap_s = 0.0f;  ///< the samples stop here
  };
  /// Bends the primitive through its waypoints (see above).
  void bendOntoWaypoints(Tracked& t) const;
  void updateHold(Tracked& t, const core::State& measured) const;
  std::optional<PrimitiveMatch> query(int first_waypoint);
  void passWaypoints(const core::State& measured);
  void startLinear(const core::State& measured);
  int nearestSample(const Tracked& t, core::Vec3 p, int from, int to) const;
  core::State stateAt(const Tracked& t, float time_s) const;

  std::vector<core::Vec3> waypoints_;
  const PrimitiveSource& source_;
  std::string model_;
  float speed_, max_lead_;
  SpeedLimits linear_limits_;
  int next_ = 0;     ///< next waypoint, as holdAtWaypoint said
  int handled_ = 0;  ///< next waypoint when the primitives were last chosen
  std::optional<Tracked> current_;
  std::optional<PrimitiveMatch> upcoming_;  ///< starts at waypoint upcoming_first_ (Eq. 4.9 target)
  int upcoming_first_ = -1;
  std::unique_ptr<LinearWaypointReference> linear_;  ///< while no primitive is tracked
  int linear_first_ = 0;  ///< index of linear_'s first waypoint in waypoints_
  int missed_queries_ = 0;
};

}  // namespace mppi
