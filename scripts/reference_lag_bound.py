#!/usr/bin/env python3
"""Lower bound on Table 5.8's d_ref max for a drone that starts at rest.

The thesis's linear reference (and ours) runs at its full speed from t = 0 while the drone hovers
level. Before the drone can follow it has to tilt, and its tilt rate is limited: whatever the
controller does, the reference gains distance until the drone has reached its speed. This script
integrates the most favourable case and prints the gap at that moment, per Table 5.8 setting:

- "altitude free": the whole thrust of the four rotors at their maximum, tilting from level at
  the peak body rate (the rate limit plus the rate loop's overshoot), no motor lag, no drag, and
  any loss of height allowed. No real flight can lag less, so this bounds d_ref max from below.
- "altitude held": the same, but the vertical thrust keeps the height (the tilt stops where the
  rotors' maximum just holds the weight); still no motor lag or drag. This bounds only flights
  that hold their height: where the first leg climbs or falls, a flight that follows it in 3D
  does better (scripts/reference_tracking_bound.py finds 0.79 m on eval-2 at n_steps 80, where
  this column says 0.97 m), so it is not a bound on d_ref max there.

With the thesis's timing (--timing leg, the default) the reference's speed at the start is the
first leg's length over n_steps steps; with --timing mean it is the mean leg's.

Only the first segment's horizontal component of the reference speed is used: leaving out the
vertical part can only make the gap smaller, so the bound stays a bound.
"""
import argparse
import json
import math


def lag_at_matched_speed(speed, horizontal_accel, dt=1e-5):
    """Gap between a reference at `speed` from t = 0 and a drone from rest with a(t, v), when the
    drone has reached `speed` (the gap grows until then); inf if it never gets there in 10 s."""
    t = v = x = 0.0
    while v < speed:
        if t > 10.0:
            return math.inf
        v += horizontal_accel(t, v) * dt
        x += v * dt
        t += dt
    return speed * t - x


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--airframe", default="data/airframes/mrs-x500.json", help="airframe JSON (mass, rpm_max, ...)")
    parser.add_argument("--track", default="data/tracks/eval-1.json", help="track JSON (start, waypoints)")
    parser.add_argument("--control-hz", type=float, default=100.0, help="reference steps per second (n_steps at this rate)")
    parser.add_argument("--rate-overshoot", type=float, default=0.085,
                        help="the rate loop's overshoot over the commanded limit (reference data: 7.7-8.5 %% at 250 Hz)")
    parser.add_argument("--n-steps", type=int, nargs="+", default=[200, 170, 140, 110, 80, 50])
    parser.add_argument("--timing", choices=["leg", "mean"], default="leg",
                        help="leg: every leg takes n_steps steps (the thesis's timing, reference_pair_time_s), so "
                             "the first leg's own length sets the start; mean: one speed, the mean leg over n_steps")
    args = parser.parse_args()

    with open(args.airframe) as f:
        frame = json.load(f)
    with open(args.track) as f:
        track = json.load(f)
    g = 9.81
    mass = frame["mass_kg"]
    thrust_max = 4 * frame["thrust_coefficient_n_per_rpm2"] * frame["rpm_max"] ** 2
    accel_max = thrust_max / mass
    tilt_rate = frame["body_rate_xy_max_rad_s"] * (1.0 + args.rate_overshoot)
    hold_tilt = math.acos(min(1.0, g / accel_max))

    points = [track["start"]] + track["waypoints"]
    pairs = [math.dist(a, b) for a, b in zip(points, points[1:])]
    mean_pair = sum(pairs) / len(pairs)
    first = [b - a for a, b in zip(points[0], points[1])]
    horizontal_share = math.hypot(first[0], first[1]) / math.dist(points[0], points[1])

    def free(t, v):
        return accel_max * math.sin(min(tilt_rate * t, math.pi / 2))

    def held(t, v):
        return g * math.tan(min(tilt_rate * t, hold_tilt))

    print(f"{frame['name']}: {accel_max:.1f} m/s^2 of thrust, tilt rate {tilt_rate:.2f} rad/s, "
          f"track {track.get('name', args.track)}: mean pair {mean_pair:.2f} m, first segment "
          f"{100 * horizontal_share:.0f} % horizontal")
    print("| n_steps | reference speed [m/s] | d_ref max >= (altitude free) [m] | (altitude held) [m] |")
    print("| --- | --- | --- | --- |")
    for n in args.n_steps:
        speed = (pairs[0] if args.timing == "leg" else mean_pair) * args.control_hz / n
        horizontal = speed * horizontal_share
        free_lag = lag_at_matched_speed(horizontal, free)
        held_lag = lag_at_matched_speed(horizontal, held)
        print(f"| {n} | {speed:.2f} | {free_lag:.2f} | {held_lag:.2f} |")


if __name__ == "__main__":
    main()
