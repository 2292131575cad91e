"""The shipped closed-loop scenarios over robot seeds, every safety mechanism off and on.

Usage: ``PURSUIT_OCP_JIT=0 python benchmarks/shipped_closed_loop.py [--seeds 8]
[--workers 2] [--ablate SCENARIO]``

Flies each shipped closed-loop scenario for robot seeds ``0 .. seeds - 1`` (camera and
odometry noise, ``robot.seed``) with every mechanism of
``closed_loop_safety.OFF`` switched off ("off": the former loop) and with every default
("on"), and prints per scenario the outcomes and RMSTE and CE (mean ± standard deviation
over the seeds) with their relative change: issue 13's "RMSTE/CE change by less than 10 %".

With ``--ablate SCENARIO`` (a file stem under ``scenarios/``) it prints instead, for that
scenario, each mechanism alone on (from every one off) and alone off (from every one on):
which mechanism moves RMSTE and CE.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from closed_loop_safety import OFF, switched_off
from pursuit_ocp import load_scenario, run_mission

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
#: The shipped scenarios flown closed loop.
SHIPPED = (
    "ex2a-closed-loop",
    "ex3a-closed-loop-08",
    "ex3a-closed-loop-12",
    "ex3a-closed-loop-18",
    "ex3b-config3-closed-loop",
    "ex3c-multiphase",
    "lab-experiment",
)


def fly(job: tuple[str, int, tuple[str, ...]]) -> tuple[str, float, float]:
    """One mission (scenario stem, robot seed, mechanisms off): outcome, RMSTE (m), CE."""
    name, seed, off = job
    base = load_scenario(SCENARIOS / f"{name}.yaml")
    sc = dataclasses.replace(base, robot=dataclasses.replace(base.robot, seed=seed))
    mission = run_mission(switched_off(sc, off))
    return mission.outcome, float(mission.metrics.rmste), float(mission.metrics.ce)


def flown(pool, name: str, seeds: int, off: tuple[str, ...]) -> list[tuple[str, float, float]]:
    """:func:`fly` over robot seeds ``0 .. seeds - 1``."""
    return list(pool.map(fly, [(name, s, off) for s in range(seeds)]))


def summary(rows) -> tuple[str, np.ndarray, np.ndarray]:
    """Outcome counts, RMSTE and CE of a list of :func:`fly` rows."""
    outcomes = ", ".join(f"{k} {v}" for k, v in sorted(Counter(r[0] for r in rows).items()))
    return outcomes, np.array([r[1] for r in rows]), np.array([r[2] for r in rows])


def change(after: np.ndarray, before: np.ndarray) -> str:
    return f"{(after.mean() / before.mean() - 1) * 100:+.1f} %"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--ablate", metavar="SCENARIO")
    args = ap.parse_args()
    every = tuple(OFF)
    with ProcessPoolExecutor(args.workers) as pool:
        if args.ablate:
            _, r_off, c_off = summary(flown(pool, args.ablate, args.seeds, every))
            _, r_on, c_on = summary(flown(pool, args.ablate, args.seeds, ()))
            print(f"all off: RMSTE {r_off.mean():.3f} CE {c_off.mean():.2f}")
            print(f"all on:  RMSTE {r_on.mean():.3f} CE {c_on.mean():.2f}")
            for name in every:
                _, r, c = summary(flown(pool, args.ablate, args.seeds, tuple(set(every) - {name})))
                _, r2, c2 = summary(flown(pool, args.ablate, args.seeds, (name,)))
                print(
                    f"{name:20} alone on: RMSTE {change(r, r_off)}, CE {change(c, c_off)}; "
                    f"alone off: RMSTE {change(r2, r_on)}, CE {change(c2, c_on)}",
                    flush=True,
                )
            return
        for name in SHIPPED:
            o_off, r_off, c_off = summary(flown(pool, name, args.seeds, every))
            o_on, r_on, c_on = summary(flown(pool, name, args.seeds, ()))
            print(
                f"{name:26} off [{o_off}] on [{o_on}]  RMSTE {r_off.mean():.3f} ± "
                f"{r_off.std(ddof=1):.3f} -> {r_on.mean():.3f} ± {r_on.std(ddof=1):.3f} "
                f"({change(r_on, r_off)})  CE {c_off.mean():.2f} ± {c_off.std(ddof=1):.2f} -> "
                f"{c_on.mean():.2f} ± {c_on.std(ddof=1):.2f} ({change(c_on, c_off)})",
                flush=True,
            )


if __name__ == "__main__":
    main()
