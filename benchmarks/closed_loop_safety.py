"""Closed-loop safety and replan times on hard missions (issues 13 and 14).

Usage: ``PURSUIT_OCP_JIT=0 python benchmarks/closed_loop_safety.py --n 200 --seed0 0
[--workers 2] [--quiet] [--off MECHANISM ...]``

Flies ``--n`` missions of :func:`pursuit_ocp.testing.hard_mission`, seeds
``seed0 .. seed0 + n - 1``, closed loop (:func:`pursuit_ocp.run_mission`, the
missions' default settings) in a process pool of ``--workers``. Set
``PURSUIT_OCP_JIT=0`` (CasADi's VM, no compiled code) for the figures the
issues quote.

Prints one line per mission, then:

* margins entered: missions whose executed path comes inside a margin by more
  than 1 mm, judged against ground truth (``metrics.msm`` of the executed path
  against the true obstacle laws, minus the margin), their count and the worst
  depth (m); and the count deeper than 1 cm;
* class switches: adopted plans that pass an obstacle the plan before came near on
  the other side (log kind ``class-switch``; ``controller.commitment``), in how many
  missions, the most in one, how many were forced (no plan of the class in force), and
  the flip-flops among them (an obstacle's second and later switches in one mission);
* intercepted: final miss <= ``mission.intercept_radius``;
* safe interceptions: intercepted with no margin entered (1 mm tolerance), count
  and %; the outcomes;
* the pooled ``replans[].solve_time_s`` of every replan after t = 0 (p50, p99,
  max) and of the first plans (t = 0: median, max), ms;
* the pooled ``replans[].replan_time_s`` after t = 0 (the whole replan, build
  excluded: what ``controller.replan_budget`` bounds; p50, p99, max, ms) and the
  count of replans over their deadline;
* with a budget, the pooled ``replans[].work_units`` after t = 0 (p50, p99, max: the
  deterministic part) and the wall time per work unit (median; of the replans over
  their deadline and of the rest: an honest work clock has the two alike, whatever
  the machine's load).

``--off`` switches safety mechanisms off for the ablation (see :data:`OFF`): each
name sets one key of ``controller`` or ``solver`` to its "off" value
(``--off replan_budget``: no replan deadline; ``--off replan_budget_max``: a deadline
that never grows; ``--off first_plan_budget``: the first plan unbounded; both budgets
off: ``--off replan_budget first_plan_budget``).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from pursuit_ocp import run_mission
from pursuit_ocp.testing import hard_mission

#: A margin counts as entered when the executed path comes deeper than this, m.
TOLERANCE = 1e-3
#: ``--off`` name -> (section, key, value that switches the mechanism off).
OFF = {
    "safety_filter": ("controller", "safety_filter", False),
    "plausible_intent": ("controller", "plausible_intent", False),
    "risk": ("controller", "risk", None),
    "tracking_allowance": ("controller", "tracking_allowance", 0.0),
    "recovery": ("controller", "recovery", False),
    "turn_rate": ("solver", "turn_rate", "off"),
    "replan_budget": ("controller", "replan_budget", None),
    "replan_budget_max": ("controller", "replan_budget_max", None),
    "first_plan_budget": ("controller", "first_plan_budget", None),
    "speed_relief": ("controller", "speed_relief", False),
    "terminal_replans": ("controller", "terminal_replans", False),
    "intent_selection": ("controller", "intent_selection", False),
    "calibrate_spread": ("controller", "calibrate_spread", False),
    "commitment": ("controller", "commitment", None),
    "lead_in_frames": ("controller", "lead_in_frames", 0),
    "halt_hypothesis": ("controller", "halt_hypothesis", False),
}


def switched_off(scenario, names):
    """``scenario`` with the mechanisms ``names`` (keys of :data:`OFF`) switched off."""
    for name in names:
        section, key, value = OFF[name]
        part = dataclasses.replace(getattr(scenario, section), **{key: value})
        scenario = dataclasses.replace(scenario, **{section: part})
    return scenario


def flip_flops(log: list[dict[str, Any]]) -> int:
    """Class switches on an obstacle that had switched before in the mission (back, or
    back and forth): each obstacle's ``class-switch`` entries beyond its first."""
    per = Counter(name for e in log if e["kind"] == "class-switch" for name in e["obstacles"])
    return sum(n - 1 for n in per.values())


def fly(job: tuple[int, tuple[str, ...]]) -> dict[str, Any]:
    """One hard mission closed loop (seed, mechanisms off): outcome, depth, miss, times."""
    seed, off = job
    t0 = time.perf_counter()
    scenario = switched_off(hard_mission(seed), off)
    mission = run_mission(scenario)
    m = mission.metrics
    depth = max(o.margin - m.msm[o.name] for o in scenario.obstacles)
    log = [e.to_dict() for e in mission.log]
    return {
        "seed": seed,
        "outcome": mission.outcome,
        "depth": float(depth),
        "final_miss": float(m.final_miss),
        "intercepted": bool(m.final_miss <= scenario.mission.intercept_radius),
        "first": [r["solve_time_s"] for r in mission.replans if r["t"] <= 0.0],
        "replans": [r["solve_time_s"] for r in mission.replans if r["t"] > 0.0],
        "replan_times": [r["replan_time_s"] for r in mission.replans if r["t"] > 0.0],
        "units": [
            (r["work_units"], r["replan_time_s"], bool(r["deadline"]))
            for r in mission.replans
            if r["t"] > 0.0 and r["work_units"] is not None
        ],
        "deadlines": sum(bool(r["deadline"]) for r in mission.replans),
        "switches": sum(e["kind"] == "class-switch" for e in log),
        "forced": sum(e["kind"] == "class-switch" and e["forced"] for e in log),
        "flips": flip_flops(log),
        "obstacles": len(scenario.obstacles),
        "wall": time.perf_counter() - t0,
    }


def summary(rows: list[dict[str, Any]]) -> list[str]:
    """The report's lines (see the module docstring)."""
    n = len(rows)
    entered = [r for r in rows if r["depth"] > TOLERANCE]
    worst_row = max(rows, key=lambda r: r["depth"])
    worst = worst_row["depth"]
    slowest = max(rows, key=lambda r: max(r["replans"], default=0.0))
    deep = sum(r["depth"] > 0.01 for r in rows)
    intercepted = sum(r["intercepted"] for r in rows)
    safe = sum(r["intercepted"] and r["depth"] <= TOLERANCE for r in rows)
    outcomes = Counter(r["outcome"] for r in rows)
    replans = np.array([t for r in rows for t in r["replans"]]) * 1e3
    first = np.array([t for r in rows for t in r["first"]]) * 1e3
    whole = np.array([t for r in rows for t in r["replan_times"]]) * 1e3
    lines = [
        f"missions: {n}",
        f"margins entered (> 1 mm): {len(entered)}; worst depth {max(worst, 0.0):.3f} m "
        f"(seed {worst_row['seed']}); deeper than 1 cm: {deep}",
        f"intercepted (final miss <= intercept_radius): {intercepted}",
        f"safe interceptions: {safe}/{n} = {100 * safe / n:.1f} %",
        "outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items())),
    ]
    switches = [r["switches"] for r in rows]
    lines.append(
        f"class switches (log kind class-switch): {sum(switches)} in {sum(map(bool, switches))}"
        f" missions (max {max(switches, default=0)} in one, seed "
        f"{max(rows, key=lambda r: r['switches'])['seed']}); forced (no plan of the class in "
        f"force): {sum(r['forced'] for r in rows)}; flip-flops (a second switch on the same "
        f"obstacle): {sum(r['flips'] for r in rows)}"
    )
    if replans.size:
        lines.append(
            f"replans after t = 0: {replans.size}; solve time p50 {np.percentile(replans, 50):.2f}"
            f" ms, p99 {np.percentile(replans, 99):.1f} ms, max {replans.max():.1f} ms"
            f" (seed {slowest['seed']})"
        )
    if whole.size:
        lines.append(
            f"replan time after t = 0 (whole replan, build excluded): p50 "
            f"{np.percentile(whole, 50):.2f} ms, p99 {np.percentile(whole, 99):.1f} ms, max "
            f"{whole.max():.1f} ms; over the deadline: {sum(r['deadlines'] for r in rows)}"
        )
    units = np.array([u for r in rows for u in r["units"]], dtype=float).reshape(-1, 3)
    if units.size:
        per = units[:, 1] / np.maximum(units[:, 0], 1e-9) * 1e6
        cut = units[:, 2] > 0
        over, rest = (float(np.median(per[c])) if c.any() else 0.0 for c in (cut, ~cut))
        lines.append(
            f"work units per replan after t = 0: p50 {np.percentile(units[:, 0], 50):.1f}, p99 "
            f"{np.percentile(units[:, 0], 99):.1f}, max {units[:, 0].max():.1f}; wall time per "
            f"unit p50 {np.median(per):.0f} us, over the deadline {over:.0f} us, the rest "
            f"{rest:.0f} us"
        )
    if first.size:
        lines.append(
            f"first plans: {first.size}; solve time median {np.median(first):.1f} ms, "
            f"max {first.max():.1f} ms"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="number of missions")
    ap.add_argument("--seed0", type=int, default=0, help="first mission seed")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    ap.add_argument("--quiet", action="store_true", help="no line per mission")
    ap.add_argument("--off", nargs="*", default=[], choices=sorted(OFF), help="ablation")
    args = ap.parse_args()
    t_all = time.perf_counter()
    seeds = range(args.seed0, args.seed0 + args.n)
    rows = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for r in pool.map(fly, [(seed, tuple(args.off)) for seed in seeds]):
            rows.append(r)
            if not args.quiet:
                print(
                    f"{r['seed']:4d} {r['outcome']:<16} obstacles {r['obstacles']} "
                    f"replans {len(r['replans']) + len(r['first']):3d} "
                    f"miss {r['final_miss']:.3f} m depth {r['depth']:+.3f} m "
                    f"switches {r['switches']} "
                    f"({r['wall']:.1f} s)",
                    flush=True,
                )
    for line in summary(rows):
        print(line)
    print(
        f"seeds {args.seed0}-{args.seed0 + args.n - 1}, off: {', '.join(args.off) or 'none'}, "
        f"{args.workers} workers, "
        f"{time.perf_counter() - t_all:.0f} s"
    )


if __name__ == "__main__":
    main()
