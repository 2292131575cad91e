"""Interception rate of the shrinking-horizon loop on random missions.

Usage: ``python benchmarks/closed_loop_rate.py [--n 50] [--seed 300] [--adaptive]
[--method neville|least-squares|kalman] [--degree 2] [--window 4] [--inflation 0.0]
[--backend auto|newton|ipopt|...]``

Missions come from :func:`pursuit_ocp.testing.random_mission` (turning targets; static, moving,
accelerating, stopping and starting obstacles; default sensor noise). Prints
one line per mission (outcome, replans, fallbacks, final miss, smallest
clearance msm - margin) and the share that ended ``ok`` (intercepted, no
margin violation).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from pursuit_ocp.mission.loop import run_mission
from pursuit_ocp.testing import random_mission


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--seed", type=int, default=300, help="first mission seed")
    ap.add_argument("--adaptive", action="store_true", help="controller.adaptive_rules")
    ap.add_argument("--method", default=None)
    ap.add_argument("--degree", type=int, default=None)
    ap.add_argument("--window", type=int, default=None)
    ap.add_argument("--inflation", type=float, default=None, help="controller.margin_inflation")
    ap.add_argument("--backend", default=None, help="solver.backend (default: the scenario's)")
    args = ap.parse_args()
    outcomes = []
    t_all = time.perf_counter()
    for k in range(args.seed, args.seed + args.n):
        sc = random_mission(np.random.default_rng(5000 + k))
        intent = sc.controller.intent
        intent = dataclasses.replace(
            intent,
            **{
                key: val
                for key, val in (
                    ("method", args.method),
                    ("degree", args.degree),
                    ("window", args.window),
                )
                if val is not None
            },
        )
        ctl = dataclasses.replace(sc.controller, intent=intent, adaptive_rules=args.adaptive)
        if args.inflation is not None:
            ctl = dataclasses.replace(ctl, margin_inflation=args.inflation)
        sc = dataclasses.replace(sc, controller=ctl)
        if args.backend is not None:
            solver = dataclasses.replace(sc.solver, backend=args.backend)
            sc = dataclasses.replace(sc, solver=solver)
        t0 = time.perf_counter()
        mission = run_mission(sc)
        m = mission.metrics
        clearance = min(m.msm[o.name] - o.margin for o in sc.obstacles)
        fb = sum(r["fallback"] for r in mission.replans)
        outcomes.append(mission.outcome)
        print(
            f"{k:4d} {mission.outcome:<16} replans {len(mission.replans):3d} fallbacks {fb:2d} "
            f"miss {m.final_miss:.3f} m clearance {clearance:+.3f} m "
            f"({time.perf_counter() - t0:.1f} s)",
            flush=True,
        )
    ok = sum(o == "ok" for o in outcomes)
    print(
        f"ok {ok}/{len(outcomes)} = {ok / len(outcomes):.0%}; "
        + ", ".join(f"{o} {outcomes.count(o)}" for o in sorted(set(outcomes)))
        + f"; {time.perf_counter() - t_all:.0f} s"
    )


if __name__ == "__main__":
    main()
