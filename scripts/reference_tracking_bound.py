#!/usr/bin/env python3
"""The best flight any controller could make against Table 5.8's linear reference, found numerically.

scripts/reference_lag_bound.py bounds d_ref max at the start in closed form, but only along the
reference's horizontal direction: "altitude free" lets the drone climb at full thrust without
counting the height it gains, "altitude held" stops the tilt where the rotors just carry the weight.
This script drops both simplifications. It searches the drone's commands (body rates and collective
thrust, piecewise constant over `--knot-s`) for the flight whose largest 3D distance to the
reference over a window is smallest:

    minimise s  subject to  |p(t_j) - r(t_j)| <= s  for every t_j in the window

- the plant: rigid body with the airframe's mass, rotor limits and quadratic drag; the rotors follow
  their command with the airframe's first-order motor lag (`motor_time_constant_s`), the body rates
  theirs with a first-order rate loop (`--rate-t63-s`, from the reference data's rate steps); each
  rate axis within `body_rate_xy_max_rad_s`; yaw held. `--ideal` removes both lags (the
  controller's own model, thrust and rates as commanded).
- the reference: the thesis's, each leg taking n_steps control periods (reference_pair_time_s).
- windows: `start` begins at rest at the start; `corner K` lets the state at the window's start be
  anything (position, velocity, attitude, rates, rotor speed are searched too), so its result
  bounds any flight however it arrived.

A flight's d_ref max over the whole track is at least its largest distance over any window, so the
smallest maximum over a window is a lower bound on Table 5.8's d_ref max. The search is SLSQP
(scipy) from two initial guesses (a plain tracker's flight and hover), so what it prints is the
best flight found, a local optimum: an estimate of that window's minimum from above, not a
proof. Beside the start it prints reference_lag_bound.py's "altitude held" gap with this plant's
lags, which holds only for flights that keep their height: where the first leg is level (eval-1)
the best flight found matches it, where it climbs (eval-2..4) the best flight follows the climb
and stays well below it.

Needs python3-scipy (Debian: apt-get install python3-scipy). A window takes 0.5-3 minutes.
"""
import argparse
import json
import math
import sys
import time

try:
    import numpy as np
    from scipy.optimize import minimize
except ImportError:
    sys.exit("reference_tracking_bound.py needs numpy and scipy: apt-get install -y python3-scipy")

from reference_lag_bound import lag_at_matched_speed  # noqa: E402 (this script's folder)

GRAVITY = 9.81
STEP_S = 0.01  # integration step: a third of the motor lag (its exponential blend is exact)


class Plant:
    def __init__(self, frame, rate_t63_s, ideal):
        self.mass = frame["mass_kg"]
        self.kf = frame["thrust_coefficient_n_per_rpm2"]
        self.rpm_min, self.rpm_max = frame["rpm_min"], frame["rpm_max"]
        self.drag = frame.get("drag_coefficient_n_s2_m2", 0.0)
        self.rate_max = frame["body_rate_xy_max_rad_s"]
        self.ideal = ideal
        self.rate_blend = 1.0 - math.exp(-STEP_S / rate_t63_s)
        self.motor_lag_s = frame["motor_time_constant_s"]
        self.rotor_blend = 1.0 - math.exp(-STEP_S / self.motor_lag_s)
        self.hover_rpm = math.sqrt(self.mass * GRAVITY / (4.0 * self.kf))

    def step(self, state, rate_cmd, rpm_cmd):
        """One STEP_S of the plant; state = (p, v, R, rates, rpm)."""
        p, v, rot, rates, rpm = state
        if self.ideal:
            rates, rpm = np.asarray(rate_cmd, float), rpm_cmd
        else:
            rates = rates + (rate_cmd - rates) * self.rate_blend
            rpm = rpm + (rpm_cmd - rpm) * self.rotor_blend
        thrust = 4.0 * self.kf * rpm * rpm
        acc = thrust / self.mass * rot[:, 2] - np.array([0.0, 0.0, GRAVITY])
        acc -= self.drag * np.linalg.norm(v) * v / self.mass
        p = p + v * STEP_S + 0.5 * acc * STEP_S * STEP_S
        v = v + acc * STEP_S
        angle = np.linalg.norm(rates) * STEP_S
        if angle > 0.0:  # exact rotation by the body rates over the step (Rodrigues)
            k = np.array([[0.0, 0.0, rates[1]], [0.0, 0.0, -rates[0]], [-rates[1], rates[0], 0.0]]) * STEP_S / angle
            rot = rot @ (np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k))
        return (p, v, rot, rates, rpm)


def tilted(roll, pitch):
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    return np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])


class Reference:
    """The thesis's linear reference: leg i from point i to i + 1 in leg_time_s."""

    def __init__(self, points, leg_time_s):
        self.points, self.leg = points, leg_time_s

    def _leg(self, t):
        return min(int(t / self.leg), len(self.points) - 2)

    def position(self, t):
        i = self._leg(t)
        f = min(t / self.leg - i, 1.0)
        return self.points[i] + f * (self.points[i + 1] - self.points[i])

    def velocity(self, t):
        i = self._leg(t)
        return (self.points[i + 1] - self.points[i]) / self.leg


def tracker_commands(plant, ref, state, t0, steps, per_knot):
    """A plain position tracker's commands over the window: one initial guess for the search."""
    commands = []
    for k in range(steps):
        if k % per_knot == 0:
            p, v, rot = state[0], state[1], state[2]
            t = t0 + k * STEP_S + 0.1
            wanted = 12.0 * (ref.position(t) - p) + 6.0 * (ref.velocity(t) - v) + np.array([0, 0, GRAVITY])
            body = rot.T @ (wanted / np.linalg.norm(wanted))
            rates = np.clip(8.0 * np.array([-body[1], body[0]]), -plant.rate_max, plant.rate_max)
            thrust = plant.mass * np.linalg.norm(wanted)
            rpm = min(max(math.sqrt(thrust / (4.0 * plant.kf)), plant.rpm_min), plant.rpm_max)
            commands.append([rates[0], rates[1], rpm])
        state = plant.step(state, np.array(commands[-1][:2]), commands[-1][2])
    return np.array(commands)


def best_window(plant, ref, t0, t1, free_entry, knot_s, max_iterations, label):
    """Smallest largest distance to the reference over [t0, t1] found, and the guess it came from."""
    steps = int(round((t1 - t0) / STEP_S))
    per_knot = int(round(knot_s / STEP_S))
    knots = -(-steps // per_knot)
    targets = np.array([ref.position(t0 + (k + 1) * STEP_S) for k in range(steps)])
    entry_vars = 11 if free_entry else 0  # offset (3), velocity (3), roll, pitch, rates (2), rpm

    def entry(x):
        if not free_entry:
            return (ref.points[0].copy(), np.zeros(3), np.eye(3), np.zeros(2), plant.hover_rpm)
        return (ref.position(t0) + x[0:3], x[3:6].copy(), tilted(x[6], x[7]), x[8:10].copy(), x[10])

    def gaps(z):  # s^2 - |p - r|^2 at every step (and at the entry): >= 0 where the flight keeps within s
        u = z[:3 * knots].reshape(knots, 3)
        state = entry(z[3 * knots:3 * knots + entry_vars])
        squared = np.empty(steps)
        for k in range(steps):
            state = plant.step(state, u[k // per_knot, :2], u[k // per_knot, 2])
            e = state[0] - targets[k]
            squared[k] = e @ e
        if free_entry:
            offset = z[3 * knots:3 * knots + 3]
            squared = np.concatenate([[offset @ offset], squared])
        return z[-1] ** 2 - squared

    r_max = plant.rate_max
    lower = [-r_max, -r_max, plant.rpm_min] * knots
    upper = [r_max, r_max, plant.rpm_max] * knots
    if free_entry:
        lower += [-3, -3, -3, -25, -25, -25, -1.5, -1.5, -r_max, -r_max, plant.rpm_min]
        upper += [3, 3, 3, 25, 25, 25, 1.5, 1.5, r_max, r_max, plant.rpm_max]
    bounds = list(zip(lower, upper)) + [(0.0, 50.0)]
    entry_guess = np.array([0, 0, 0, *ref.velocity(t0), 0, 0, 0, 0, plant.hover_rpm]) if free_entry else np.zeros(0)
    guesses = {
        "tracker": tracker_commands(plant, ref, entry(entry_guess), t0, steps, per_knot),
        "hover": np.tile([0.0, 0.0, plant.hover_rpm], (knots, 1)),
    }
    best = (math.inf, "")
    for name, commands in guesses.items():
        started = time.time()
        z = np.concatenate([commands.ravel(), entry_guess, [0.0]])
        z[-1] = math.sqrt(-gaps(z).min()) + 0.01
        result = minimize(lambda z: z[-1], z, jac=lambda z: np.eye(len(z))[-1], method="SLSQP", bounds=bounds,
                          constraints=[{"type": "ineq", "fun": gaps}],
                          options={"maxiter": max_iterations, "ftol": 1e-7})
        flown = result.x.copy()
        flown[-1] = 0.0
        value = math.sqrt(max(0.0, -gaps(flown).min()))  # the flight's own maximum, feasible or not
        print(f"  {label}, from the {name}'s flight ({z[-1]:.2f} m): {value:.3f} m after {result.nit} iterations, "
              f"{time.time() - started:.0f} s ({result.message})", file=sys.stderr, flush=True)
        best = min(best, (value, name))
    return best


def held_height_lag(plant, points, leg_time_s, rate_t63_s):
    """Closed form, scripts/reference_lag_bound.py's "altitude held" with this plant's lags: the
    horizontal gap when the drone has reached the first leg's horizontal speed, tilting at the
    rate limit (about the axis the box of rate limits allows most of) behind the rate loop, the
    rotors spinning up behind their lag, the tilt stopping where the thrust just holds the height."""
    d = points[1] - points[0]
    speed = math.hypot(d[0], d[1]) / leg_time_s
    heading = math.atan2(d[1], d[0])
    tilt_rate = plant.rate_max / max(abs(math.cos(heading)), abs(math.sin(heading)))
    weight = plant.mass * GRAVITY

    def tilt_limit(t):  # the tilt at which the thrust the rotors can give at t just holds the height
        rpm = plant.rpm_max if plant.ideal else plant.rpm_max - (plant.rpm_max - plant.hover_rpm) * math.exp(
            -t / plant.motor_lag_s)
        return math.acos(min(1.0, weight / (4.0 * plant.kf * rpm * rpm)))

    def tilt_reached(t):  # at the rate limit, behind the rate loop's first-order response
        if plant.ideal:
            return tilt_rate * t
        return tilt_rate * (t - rate_t63_s * (1.0 - math.exp(-t / rate_t63_s)))

    def accel(t, v):
        return GRAVITY * math.tan(min(tilt_reached(t), tilt_limit(t))) - plant.drag * v * v / plant.mass

    return lag_at_matched_speed(speed, accel, dt=1e-4)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--airframe", default="data/airframes/mrs-x500.json", help="airframe JSON (sim_client's format)")
    parser.add_argument("--track", nargs="+", default=["data/tracks/eval-1.json"], help="track JSON files")
    parser.add_argument("--n-steps", type=int, default=80, help="control periods per leg (Table 5.8's n_steps)")
    parser.add_argument("--control-hz", type=float, default=100.0, help="control rate the n_steps count in")
    parser.add_argument("--corner", type=int, nargs="*", default=[],
                        help="also bound these waypoints' corners (1 = the first waypoint), the entry state free")
    parser.add_argument("--corner-window-s", type=float, nargs=2, default=[0.5, 0.6], metavar=("BEFORE", "AFTER"),
                        help="a corner's window around the moment the reference turns there [s]")
    parser.add_argument("--start-window-s", type=float, default=0.0,
                        help="the start's window [s] (0: the first leg's time)")
    parser.add_argument("--rate-t63-s", type=float, default=0.044,
                        help="the rate loop's time constant (reference data: t63 0.044-0.052 s at 250 Hz)")
    parser.add_argument("--ideal", action="store_true", help="no motor lag or rate loop: thrust and rates as commanded")
    parser.add_argument("--knot-s", type=float, default=0.04, help="how long each searched command is held [s]")
    parser.add_argument("--max-iterations", type=int, default=300, help="SLSQP iterations per initial guess")
    args = parser.parse_args()
    if args.n_steps <= 0 or args.control_hz <= 0 or args.knot_s <= 0 or args.rate_t63_s <= 0:
        parser.error("--n-steps, --control-hz, --knot-s and --rate-t63-s must be positive")

    with open(args.airframe) as f:
        plant = Plant(json.load(f), args.rate_t63_s, args.ideal)
    leg_time = args.n_steps / args.control_hz
    print(f"{args.airframe}, {'ideal' if args.ideal else 'motor lag and rate loop'}, n_steps {args.n_steps} "
          f"(every leg {leg_time:.2f} s), commands held {args.knot_s} s")
    print("| track | window | reference speed [m/s] | altitude held, closed form [m] | best flight found [m] | from |")
    print("| --- | --- | --- | --- | --- | --- |")
    for path in args.track:
        with open(path) as f:
            track = json.load(f)
        points = np.array([track["start"]] + track["waypoints"], float)
        ref = Reference(points, leg_time)
        name = track.get("name", path)
        for k in args.corner:  # before the minutes of searching, not after
            if not 1 <= k <= len(points) - 2:
                parser.error(f"--corner {k}: {name} has corners at waypoints 1..{len(points) - 2}")
        window = args.start_window_s or leg_time
        value, guess = best_window(plant, ref, 0.0, window, False, args.knot_s, args.max_iterations, f"{name} start")
        closed = held_height_lag(plant, points, leg_time, args.rate_t63_s)
        speed = np.linalg.norm(points[1] - points[0]) / leg_time
        print(f"| {name} | start, [0, {window:.2f}] s | {speed:.2f} | {closed:.2f} | {value:.2f} | {guess} |", flush=True)
        for k in args.corner:
            turn = k * leg_time
            before, after = args.corner_window_s
            value, guess = best_window(plant, ref, turn - before, turn + after, True, args.knot_s,
                                       args.max_iterations, f"{name} corner {k}")
            v_in, v_out = np.linalg.norm(ref.velocity(turn - 1e-6)), np.linalg.norm(ref.velocity(turn + 1e-6))
            print(f"| {name} | corner {k}, [{turn - before:.2f}, {turn + after:.2f}] s | {v_in:.2f} -> {v_out:.2f} "
                  f"| - | {value:.2f} | {guess} |", flush=True)


if __name__ == "__main__":
    main()
