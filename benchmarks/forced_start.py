"""Can a mission's start be kept out of every margin at all? (issue 13's forced intrusions)

Usage: ``python benchmarks/forced_start.py SEED [SEED ...] [--horizon 1.0]``

For each hard mission (:func:`pursuit_ocp.testing.hard_mission`) it flies the robot's
unicycle from the mission's start (at rest, its heading) through every two-phase manoeuvre
of a grid, against the obstacles' *true* laws: a constant turn rate ``w1`` held until
``t1``, standing or at full speed, then full speed at a constant turn rate ``w2`` (11 turn
rates from -max to +max each, ``t1`` in 0, 0.04, ..., 0.56 s), with the robot's saturation
speed, turn rate and acceleration limit (Euler steps of ``robot.sim_step``). It prints the
best least clearance to the nominal margins over the first ``--horizon`` seconds (m; < 0:
no manoeuvre of the grid keeps the margins, whatever the planner knew) and the manoeuvre.
It is evidence for an intrusion the robot could not avoid, not a proof (the grid is finite).
"""

from __future__ import annotations

import argparse
import math
from itertools import product

import numpy as np

from pursuit_ocp.testing import hard_mission

TURNS = 11
SWITCHES = np.arange(0.0, 0.6, 0.04)


def least_clearance(scenario, w1: float, t1: float, w2: float, standing: bool, horizon: float):
    """The least clearance (m) of one manoeuvre to every nominal margin over ``horizon`` s."""
    cfg = scenario.robot
    x, y = scenario.pursuer.start
    th, v, dt = scenario.pursuer.heading, 0.0, cfg.sim_step
    steps = int(round(horizon / dt))
    times = dt * np.arange(1, steps + 1)
    path = np.empty((steps, 2))
    for k in range(steps):
        first = k * dt < t1
        v_cmd = 0.0 if (first and standing) else cfg.max_speed
        w = w1 if first else w2
        v_new = v + float(np.clip(v_cmd - v, -cfg.max_acceleration * dt, cfg.max_acceleration * dt))
        th += w * dt
        x += v_new * dt * math.cos(th)
        y += v_new * dt * math.sin(th)
        v = v_new
        path[k] = (x, y)
    least = math.inf
    for o in scenario.obstacles:
        gap = np.hypot(*(path - o.motion.position(times)).T) - o.margin
        least = min(least, float(gap.min()))
    return least


def best_escape(scenario, horizon: float):
    """The best least clearance over the grid (m) and its manoeuvre."""
    w_max = scenario.robot.max_turn_rate
    turns = np.linspace(-w_max, w_max, TURNS)
    best = (-math.inf, None)
    for w1, t1, w2, standing in product(turns, SWITCHES, turns, (True, False)):
        c = least_clearance(scenario, w1, t1, w2, standing, horizon)
        if c > best[0]:
            best = (c, (w1, t1, w2, standing))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("--horizon", type=float, default=1.0)
    args = ap.parse_args()
    for seed in args.seeds:
        clearance, (w1, t1, w2, standing) = best_escape(hard_mission(seed), args.horizon)
        how = "standing" if standing else "at full speed"
        print(
            f"seed {seed}: best least clearance {clearance:+.4f} m over {args.horizon:g} s "
            f"(turn {math.degrees(w1):+.0f} deg/s {how} until {t1:.2f} s, "
            f"then full speed at {math.degrees(w2):+.0f} deg/s)",
            flush=True,
        )


if __name__ == "__main__":
    main()
