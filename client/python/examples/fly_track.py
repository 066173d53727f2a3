#!/usr/bin/python3
"""Flies a track against a running mppi-server from Python, with a tiny simulator: thrust along
the body z axis, the commanded body rates taken as flown (the server's own model adds rotor
limits and RK4; this is the smallest loop that flies).
    PYTHONPATH=build/client/python client/python/examples/fly_track.py --server 127.0.0.1:50051
"""
import argparse
import math

import mppi_client


def simulate(state, command, mass, dt, g=9.81):
    """One control period of the tiny simulator: returns the next state."""
    w, x, y, z = state.orientation
    wx, wy, wz = command.body_rate
    # q <- q + dt/2 q (0, omega), normalised
    q = (w - 0.5 * dt * (x * wx + y * wy + z * wz), x + 0.5 * dt * (w * wx + y * wz - z * wy),
         y + 0.5 * dt * (w * wy - x * wz + z * wx), z + 0.5 * dt * (w * wz + x * wy - y * wx))
    n = math.sqrt(sum(c * c for c in q))
    q = tuple(c / n for c in q)
    body_z = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
    a = tuple(command.thrust / mass * b for b in body_z)
    v = (state.velocity[0] + a[0] * dt, state.velocity[1] + a[1] * dt, state.velocity[2] + (a[2] - g) * dt)
    p = tuple(state.position[i] + v[i] * dt for i in range(3))
    return mppi_client.State(position=p, orientation=q, velocity=v, body_rate=command.body_rate)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--max-time-s", type=float, default=30.0)
    args = parser.parse_args()
    waypoints = [(4, 0, 5), (7, 3, 5.5), (4, 6, 5), (0, 3, 5)]
    with mppi_client.Client(args.server) as client:                      # the flight itself:
        session = client.open_session(waypoints, settings={"rollouts": 256})
        mass, dt = session.accepted.model.mass_kg, session.control_period_s
        state, t = mppi_client.State(position=(0, 0, 5)), 0.0
        while t < args.max_time_s:
            command = session.step(state, stamp_s=t)
            if command.track_complete:
                break
            state, t = simulate(state, command, mass, dt), t + dt
        session.close()
    print(f"passed {command.waypoints_passed}/{len(waypoints)} waypoints in {t:.2f} s"
          f" (last solve {command.solve_s * 1e6:.0f} us)")
    return 0 if command.track_complete else 1


if __name__ == "__main__":
    raise SystemExit(main())
