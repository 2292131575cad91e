"""Can a mission's start be kept out of every margin at all? (issue 13's forced intrusions)

Usage: ``python benchmarks/forced_start.py SEED [SEED ...] [--horizon 1.0] [--first-draw]``

For each hard mission (:func:`pursuit_ocp.testing.hard_mission`; with ``--first-draw``
the seed's first draw, before any screen) it flies the robot's unicycle from the
mission's start (at rest, its heading) through every two-phase manoeuvre of a grid,
against the obstacles' *true* laws (:func:`pursuit_ocp.testing.escape.start_escape`: a
constant turn rate ``w1`` held until ``t1``, standing or at full speed, then full speed
at a constant turn rate ``w2``; the robot's saturation speed, turn rate and acceleration
limit). It prints the best least clearance to the nominal margins over the first
``--horizon`` seconds (m; < 0: no manoeuvre of the grid keeps the margins, whatever the
planner knew) and the manoeuvre. It is evidence for an intrusion the robot could not
avoid, not a proof (the grid is finite). The hard missions' screen rejects a draw whose
escape is < 0 over 1 s, so every ``hard_mission`` prints >= 0 there; seed 20's first
draw (``--first-draw``), the hard mission 20 until 2026-12-24, prints -0.0352 m.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from pursuit_ocp import scenario_from_dict
from pursuit_ocp.testing import draw_hard_mission, hard_mission, start_escape
from pursuit_ocp.testing.escape import ESCAPE_HORIZON


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("--horizon", type=float, default=ESCAPE_HORIZON)
    ap.add_argument("--first-draw", action="store_true", help="the seed's first draw, unscreened")
    args = ap.parse_args()
    for seed in args.seeds:
        if args.first_draw:
            draw = draw_hard_mission(np.random.default_rng(seed), name=f"hard-{seed}")
            scenario = scenario_from_dict(draw.scenario)
        else:
            scenario = hard_mission(seed)
        clearance, (w1, t1, w2, standing) = start_escape(scenario, args.horizon)
        how = "standing" if standing else "at full speed"
        print(
            f"seed {seed}: best least clearance {clearance:+.4f} m over {args.horizon:g} s "
            f"(turn {math.degrees(w1):+.0f} deg/s {how} until {t1:.2f} s, "
            f"then full speed at {math.degrees(w2):+.0f} deg/s)",
            flush=True,
        )


if __name__ == "__main__":
    main()
