"""Replanning speed, side by side in one run (issue 8).

Measures, on the paper's Ex. 2a (N = 50, one obstacle):

* ours: solver build per back end (Newton fast path, IPOPT, fatrop), the
  open-loop plan (the whole multi-start search, default back end), and the
  warm replan the closed loop does (start moved 1 cm, warm start from the
  previous plan) with each back end, plus the median ``replans[].solve_time_s``
  and ``build_time_s`` of a real closed-loop mission (solver cache emptied first), with
  ``solver.turn_rate`` on (``auto``, the closed-loop default) and off;
* rockit 0.6.7 (multiple shooting, RK4) with fatrop and with IPOPT: build and
  warm re-solve through ``ocp.to_function``;
* scipy ``solve_bvp`` on the PMP system, seeded from the direct solution;

Ours is measured twice: with the Newton path's functions in CasADi's virtual
machine (a fresh machine's first run) and compiled (``pursuit_ocp.solvers.jit``: built
once per machine, then loaded from the cache). Then the scaling of the
open-loop plan time (virtual machine) in N (25 ... 800) and in the
number of obstacles m (1 ... 32, the extra ones far from the route), each
row checked against IPOPT's plan of the same instance (same optimum to 1e-6).

Then cold plans (``--cold``, virtual machine): every shipped open-loop
scenario planned with the default back end and with ``solver.backend: ipopt``
(summed times, their ratio, the slowest plan in units of rockit + fatrop's warm
re-solve, same optimum to 1e-6), the first plans (t = 0 multi-start, build
excluded) of the ``--missions`` hard random missions and the shipped closed-loop
scenarios, and the share of launched starts the Newton path solves itself
(the rest fail over to IPOPT, or are left: a failed coarse start of a class
another start reached).

Closed loop (``--missions``, default 100, the same hard missions as ``--cold``): every
replan after t = 0 of the hard random missions (:func:`pursuit_ocp.testing.hard_mission`,
seeds 0..n-1) and of the shipped closed-loop scenarios (``controller.mode: shrinking``,
flown on the simulated robot), in a pool of ``--workers`` processes: pooled
``replans[].replan_time_s`` p50/p99/max and the first plans' ``solve_time_s`` max, each
also as a ratio to the unit (rockit + fatrop warm re-solve of Ex. 2a, measured in the
same run: the median of five rounds, three before the closed loop and two after it),
with the outcome counts and the replans over their deadline;
``--budget on|off|both`` flies them with the default ``controller.replan_budget`` and/or
without one (null).

Timings are medians over interleaved repetitions in one process; report
ratios, since absolute times drift on a shared machine. rockit is a
benchmark-only dependency: ``pip install rockit-meco==0.6.7``. Run on
``PURSUIT_OCP_JIT=0`` for the closed-loop figures.

Usage: python benchmarks/replan_speed.py [--reps 15] [--quick] [--cold] [--closed-loop-only]
[--missions 100] [--workers 2] [--budget both] [--json OUT]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from pursuit_ocp import (
    ProblemData,
    load_scenario,
    plan_direct,
    problem_from_scenario,
    scenario_from_dict,
)
from pursuit_ocp.mission.loop import run_mission
from pursuit_ocp.mission.replan import warm_guess
from pursuit_ocp.solvers.backends import clear_transcriptions
from pursuit_ocp.solvers.transcription import DirectTranscription
from pursuit_ocp.solvers.bvp import solve_indirect
from pursuit_ocp.solvers.newton import CondensedNewton
from pursuit_ocp.testing import hard_mission_dict

ROOT = Path(__file__).resolve().parents[1]
EX2A = ROOT / "scenarios" / "ex2a-transverse.yaml"


def median_ms(fn, reps, warmup=0):
    """Median wall time of ``fn()`` over ``reps`` calls, ms, after ``warmup`` untimed calls.

    The warm re-solves (the unit, and ours against it) are timed after ``reps`` untimed
    calls: a process's first calls run cold (measured: rockit + fatrop's first 15 warm
    re-solves 8.5 ms, the next 5.9-6.1 ms), and a unit measured cold flatters every ratio
    to it."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


@contextlib.contextmanager
def functions(compiled: bool, nodes=(12, 50)):
    """Run with the Newton path's functions compiled (from the cache, compiled first if
    needed) or in CasADi's virtual machine; the solver cache is emptied on entry and exit."""
    before = os.environ.get("PURSUIT_OCP_JIT")
    os.environ["PURSUIT_OCP_JIT"] = "1" if compiled else "0"
    clear_transcriptions()
    try:
        if compiled:
            for n in nodes:  # with and without the turn term (closed loop: solver.turn_rate)
                for turn in (False, True):
                    if not CondensedNewton(1, n, turn=turn).compile(wait=True):
                        raise SystemExit("no C compiler: cannot measure the compiled functions")
            clear_transcriptions()
        yield
    finally:
        clear_transcriptions()
        if before is None:
            os.environ.pop("PURSUIT_OCP_JIT")
        else:
            os.environ["PURSUIT_OCP_JIT"] = before


def ours(data: ProblemData, reps: int) -> dict:
    out = {}
    with functions(compiled=False):
        t = time.perf_counter()
        CondensedNewton(data.n_obstacles, 50)
        out["build_newton_ms"] = 1e3 * (time.perf_counter() - t)
    for backend in ("ipopt", "fatrop"):
        t = time.perf_counter()
        DirectTranscription(data.n_obstacles, 50, solver=backend)
        out[f"build_{backend}_ms"] = 1e3 * (time.perf_counter() - t)
    moved = dataclasses.replace(data, start=data.start + np.array([0.01, 0.0]))
    for compiled, tag in ((False, ""), (True, "_compiled")):
        with functions(compiled):
            first = plan_direct(data, nodes=50)  # builds (cached) and searches
            out[f"open_loop_plan{tag}_ms"] = median_ms(lambda: plan_direct(data, nodes=50), reps)
            guess = (warm_guess(first.trajectory, moved, 50),)
            for backend in ("newton", "ipopt", "fatrop") if not compiled else ("newton",):
                res = plan_direct(moved, nodes=50, backend=backend, initial_guesses=guess)
                out[f"warm_{backend}{tag}_ms"] = median_ms(
                    lambda b=backend: plan_direct(
                        moved, nodes=50, backend=b, initial_guesses=guess
                    ),
                    reps,
                    warmup=reps,
                )
                out[f"warm_{backend}{tag}_cost"] = res.cost
    out["open_loop_starts"] = first.stats.n_starts
    out["open_loop_solver"] = first.stats.name
    out["cost"] = first.cost
    out["cost_ipopt"] = plan_direct(data, nodes=50, backend="ipopt").cost
    out["open_loop_plan_ipopt_ms"] = median_ms(
        lambda: plan_direct(data, nodes=50, backend="ipopt"), reps
    )
    return out


def closed_loop_replans(compiled: bool, turn_rate: str = "auto") -> dict:
    raw = yaml.safe_load(EX2A.read_text())
    raw["name"] = "ex2a-closed-loop-bench"
    raw["controller"] = {"mode": "shrinking"}
    raw.setdefault("solver", {})["turn_rate"] = turn_rate
    with functions(compiled):  # the mission's first plan reports its real build time
        mission = run_mission(scenario_from_dict(raw))
    warm = [r["solve_time_s"] for r in mission.replans if not r.get("multistart")]
    return {
        "replans": len(mission.replans),
        "outcome": mission.outcome,
        "median_warm_replan_ms": 1e3 * statistics.median(warm) if warm else math.nan,
        "build_time_s": mission.plan.stats.build_time_s if mission.plan else math.nan,
    }


def rockit_ex2a(data: ProblemData, first, solver: str, reps: int) -> dict:
    import casadi as ca
    from rockit import MultipleShooting, Ocp

    t_build = time.perf_counter()
    ocp = Ocp(t0=0, T=float(data.t_final))
    x, y = ocp.state(), ocp.state()
    v, th = ocp.control(), ocp.control()
    p0 = ocp.parameter(2)
    ocp.set_der(x, v * ca.cos(th))
    ocp.set_der(y, v * ca.sin(th))
    # Ex. 2a's laws, written out for rockit (it takes the time symbol directly).
    t = ocp.t
    tx, ty = 7.0, 6.0 + 0.2 * t
    ox, oy = 7.0 + 2 * math.cos(math.radians(135)) * t, 2 * math.sin(math.radians(135)) * t
    ocp.add_objective(
        ocp.integral(
            -data.w_v * ca.log(data.v_max - v)
            - data.w_b[0] * ca.log((x - ox) ** 2 + (y - oy) ** 2 - data.margins[0] ** 2)
            + data.w_d * ((x - tx) ** 2 + (y - ty) ** 2)
        )
    )
    ocp.subject_to(ocp.at_t0(x) == p0[0])
    ocp.subject_to(ocp.at_t0(y) == p0[1])
    end = data.target_end()
    ocp.subject_to(ocp.at_tf(x) == end[0])
    ocp.subject_to(ocp.at_tf(y) == end[1])
    ocp.subject_to(0 <= (v <= data.v_max - 1e-6))
    ocp.method(MultipleShooting(N=50, intg="rk"))
    if solver == "fatrop":
        ocp.solver(
            "fatrop",
            {
                "structure_detection": "auto",
                "expand": True,
                "print_time": False,
                "fatrop": {"print_level": 0},
            },
        )
    else:
        ocp.solver(
            "ipopt", {"expand": True, "print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}
        )
    ocp.set_value(p0, data.start)
    X, Y = ocp.sample(x, grid="control")[1], ocp.sample(y, grid="control")[1]
    V, TH = ocp.sample(v, grid="control-")[1], ocp.sample(th, grid="control-")[1]
    fn = ocp.to_function("rockit_ex2a", [p0, X, Y, V, TH], [X, Y, V, TH])
    build = time.perf_counter() - t_build
    tr = first.trajectory
    sol = fn(data.start, tr.x, tr.y, tr.v[:-1], tr.theta[:-1])
    moved = data.start + np.array([0.01, 0.0])
    warm = median_ms(lambda: fn(moved, *sol), reps, warmup=reps)
    return {f"rockit_{solver}_build_ms": 1e3 * build, f"rockit_{solver}_warm_ms": warm}


def scaling_in_n(data: ProblemData, nodes=(25, 50, 100, 200, 400, 800), reps=3) -> dict:
    rows = {}
    for n in nodes:
        plan_direct(data, nodes=n)
        res = plan_direct(data, nodes=n)
        rows[n] = {
            "ms": median_ms(lambda: plan_direct(data, nodes=n), reps),
            "success": res.success,
            "cost": res.cost,
            "solver": res.stats.name,
            "same_optimum_as_ipopt": same_optimum(res, plan_direct(data, nodes=n, backend="ipopt")),
        }
    return rows


def with_far_obstacles(data: ProblemData, m: int) -> ProblemData:
    """``data`` plus static obstacles far from the route (8-20 m away)."""
    rng = np.random.default_rng(m)
    extra = []
    for _ in range(m - data.n_obstacles):
        r, a = rng.uniform(8, 20), rng.uniform(0, 2 * np.pi)
        pos = np.array([5.0, 5.0]) + r * np.array([np.cos(a), np.sin(a)])
        extra.append(lambda t, pos=pos: np.tile(pos, (np.size(t), 1)))
    k = len(extra)
    return dataclasses.replace(
        data,
        obstacles=data.obstacles + tuple(extra),
        margins=np.concatenate([data.margins, np.full(k, 0.5)]),
        w_b=np.concatenate([data.w_b, np.full(k, 0.8)]),
        names=data.names + tuple(f"far{i}" for i in range(k)),
    )


def scaling_in_m(data: ProblemData, counts=(1, 2, 4, 8, 16, 32), reps=3) -> dict:
    rows = {}
    for m in counts:
        d = with_far_obstacles(data, m)
        res = plan_direct(d, nodes=50)
        rows[m] = {
            "ms": median_ms(lambda: plan_direct(d, nodes=50), reps),
            "success": res.success,
            "cost": res.cost,
            "starts": res.stats.n_starts,
            "solver": res.stats.name,
            "same_optimum_as_ipopt": same_optimum(res, plan_direct(d, nodes=50, backend="ipopt")),
        }
    return rows


class _FirstPlan(BaseException):
    """Raised by the recording planner to stop a mission at its first plan."""


def first_plan_problem(scenario) -> ProblemData:
    """The problem of a mission's first plan (t = 0), as the closed loop builds it."""
    got: dict = {}

    def planner(data, initial_guesses=None):
        got["data"] = data
        raise _FirstPlan  # not an Exception: the replanner does not catch it

    with contextlib.suppress(_FirstPlan):
        run_mission(scenario, planner=planner)
    return got["data"]


def timed_pair(data: ProblemData, kwargs: dict) -> dict:
    """The default back end's and IPOPT's plan of ``data`` (built first), timed once each."""
    plan_direct(data, **kwargs)
    plan_direct(data, **{**kwargs, "backend": "ipopt"})
    t = time.perf_counter()
    fast = plan_direct(data, **kwargs)
    t_fast = time.perf_counter() - t
    t = time.perf_counter()
    ref = plan_direct(data, **{**kwargs, "backend": "ipopt"})
    t_ref = time.perf_counter() - t
    starts = [s for s in fast.starts if s.solver == "newton" or s.failover]
    return {
        "ms": 1e3 * t_fast,
        "ipopt_ms": 1e3 * t_ref,
        "same_or_better": bool(
            fast.success and ref.success and fast.cost <= ref.cost + 1e-6 * max(1.0, abs(ref.cost))
        ),
        "launched": len(starts),
        "failovers": sum(bool(s.failover) for s in starts),
        # a failed coarse start the search did not fail over is launched, not solved
        "newton_solved": sum(s.solver == "newton" and s.success for s in starts),
    }


def cold_plans(n_missions: int) -> dict:
    """Cold multi-start plans: the shipped open-loop scenarios, and the first plans of
    hard missions and the shipped closed-loop scenarios (see the module docstring)."""
    from pursuit_ocp.planning.plan import solver_kwargs
    from pursuit_ocp.testing import hard_mission

    shipped, first = {}, {}
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        sc = load_scenario(path)
        kwargs = {**solver_kwargs(sc.solver), "backend": "auto"}
        if sc.controller.mode == "open-loop":
            shipped[path.stem] = timed_pair(problem_from_scenario(sc), kwargs)
        else:
            first[path.stem] = timed_pair(first_plan_problem(sc), kwargs)
    for seed in range(n_missions):
        sc = hard_mission(seed)
        kwargs = {**solver_kwargs(sc.solver), "backend": "auto"}
        first[f"hard{seed}"] = timed_pair(first_plan_problem(sc), kwargs)
    return {"shipped": shipped, "first": first}


def same_optimum(a, b, rtol=1e-6) -> bool:
    """Both plans succeeded with the same cost to ``rtol``."""
    return bool(a.success and b.success and abs(a.cost - b.cost) <= rtol * max(1.0, abs(b.cost)))


def slope(rows: dict, lo, hi) -> float:
    return math.log(rows[hi]["ms"] / rows[lo]["ms"]) / math.log(hi / lo)


def shipped_closed_loop() -> list[dict]:
    """The shipped closed-loop scenarios as plain data, flown on the simulated robot."""
    out = []
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        raw = yaml.safe_load(path.read_text())
        if raw.get("controller", {}).get("mode") == "shrinking":
            raw["robot"] = {**raw.get("robot", {}), "kind": "unicycle"}
            out.append(raw)
    return out


def fly_pooled(job: tuple[dict, bool]) -> dict:
    """One mission (plain scenario data; ``budget`` False: replan_budget null)."""
    raw, budget = job
    if not budget:
        raw = {**raw, "controller": {**raw.get("controller", {}), "replan_budget": None}}
    mission = run_mission(scenario_from_dict(raw))
    first = mission.replans[0]["t"]
    return {
        "name": raw["name"],
        "outcome": mission.outcome,
        "first": [r["solve_time_s"] for r in mission.replans if r["t"] <= first],
        "replans": [r["replan_time_s"] for r in mission.replans if r["t"] > first],
        "deadlines": sum(bool(r["deadline"]) for r in mission.replans),
    }


def closed_loop_pool(missions: int, workers: int, budget: bool) -> dict:
    """Pooled replan times and outcomes of the hard missions and shipped scenarios."""
    jobs = [(hard_mission_dict(seed), budget) for seed in range(missions)]
    jobs += [(raw, budget) for raw in shipped_closed_loop()]
    with ProcessPoolExecutor(workers) as pool:
        rows = list(pool.map(fly_pooled, jobs))
    times = np.array([t for r in rows for t in r["replans"]]) * 1e3
    first = np.array([t for r in rows for t in r["first"]]) * 1e3
    p50, p99 = np.percentile(times, [50, 99])
    out = {
        "missions": len(rows),
        "replans": int(times.size),
        "replan_p50_ms": float(p50),
        "replan_p99_ms": float(p99),
        "replan_max_ms": float(times.max()),
        "first_plan_max_ms": float(first.max()),
        "replan_max_of": max(rows, key=lambda r: max(r["replans"], default=0.0))["name"],
        "first_plan_max_of": max(rows, key=lambda r: max(r["first"], default=0.0))["name"],
        "deadlines": sum(r["deadlines"] for r in rows),
        "outcomes": dict(Counter(r["outcome"] for r in rows)),
        "per_mission": {r["name"]: r["outcome"] for r in rows},
    }
    return out


def in_units(row: dict, unit_ms: float) -> None:
    """Add the ``*_units`` figures of a :func:`closed_loop_pool` row (unit_ms: ms)."""
    if math.isfinite(unit_ms):
        for key in ("replan_p50", "replan_p99", "replan_max", "first_plan_max"):
            row[f"{key}_units"] = row[f"{key}_ms"] / unit_ms


def unit_rounds(data: ProblemData, first, reps: int, rounds: int) -> list[float]:
    """``rounds`` fresh measurements of the unit (rockit + fatrop's warm re-solve), ms."""
    return [
        rockit_ex2a(data, first, "fatrop", reps)["rockit_fatrop_warm_ms"] for _ in range(rounds)
    ]


def print_closed_loop(tag: str, row: dict, unit_ms: float) -> None:
    unit = f"; unit (rockit + fatrop warm) {unit_ms:.3f} ms" if math.isfinite(unit_ms) else ""
    print(f"closed loop, {tag}: {row['missions']} missions, {row['replans']} replans{unit}")
    for key in ("replan_p50", "replan_p99", "replan_max", "first_plan_max"):
        ratio = f" = {row[key + '_units']:.1f} units" if key + "_units" in row else ""
        where = f" ({row[key + '_of']})" if key + "_of" in row else ""
        print(f"  {key:16s} {row[key + '_ms']:9.2f} ms{ratio}{where}")
    outcomes = ", ".join(
        f"{k} {row['outcomes'].get(k, 0)}"
        for k in ("ok", "margin_violated", "missed", "solver_failed")
    )
    print(f"  outcomes: {outcomes}; replans over the deadline: {row['deadlines']}")


def print_cold(cold: dict, unit_ms: float) -> None:
    """The cold-plan lines: sums and ratio, slowest in units, same optimum, Newton share."""
    for name, rows in (
        ("shipped open-loop plans", cold["shipped"]),
        ("first plans", cold["first"]),
    ):
        ms = np.array([r["ms"] for r in rows.values()])
        ref = np.array([r["ipopt_ms"] for r in rows.values()])
        launched = sum(r["launched"] for r in rows.values())
        solved = sum(r["newton_solved"] for r in rows.values())
        slowest = max(rows, key=lambda k: rows[k]["ms"])
        print(
            f"{name}: {len(rows)}; sum {ms.sum():.0f} ms vs IPOPT-only {ref.sum():.0f} ms "
            f"(ratio {ref.sum() / ms.sum():.2f}); median {np.median(ms):.1f} ms; slowest "
            f"{ms.max():.1f} ms ({slowest}) = {ms.max() / unit_ms:.1f} units "
            f"(rockit+fatrop warm {unit_ms:.2f} ms); same optimum as IPOPT (or better): "
            f"{sum(r['same_or_better'] for r in rows.values())} of {len(rows)}; Newton solves "
            f"{solved} of {launched} launched starts ({100 * solved / max(launched, 1):.1f} %)"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--quick", action="store_true", help="skip the scaling studies")
    ap.add_argument("--cold", action="store_true", help="measure the cold plans too")
    ap.add_argument(
        "--closed-loop-only", action="store_true", help="measure the unit and the closed loop only"
    )
    ap.add_argument(
        "--missions", type=int, default=100, help="hard missions (closed loop, --cold; 0: none)"
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--budget", choices=("on", "off", "both"), default="both")
    ap.add_argument("--json", help="write all figures here")
    args = ap.parse_args()
    data = problem_from_scenario(load_scenario(EX2A))
    first = plan_direct(data, nodes=50)
    res = {} if args.closed_loop_only else ours(data, args.reps)
    rounds: list[float] = []
    try:
        for solver in ("fatrop",) if args.closed_loop_only else ("fatrop", "ipopt"):
            res.update(rockit_ex2a(data, first, solver, args.reps))
        # The unit is noisy from process to process and over a run (8.7-9.3 ms in a
        # benchmark's first round, 5.6-6.1 ms in the next ones): it is the median of five
        # rounds, three before the closed loop and two after it.
        rounds = [res["rockit_fatrop_warm_ms"], *unit_rounds(data, first, args.reps, 2)]
    except ImportError:
        print("rockit not installed (pip install rockit-meco==0.6.7): skipping it")
    rows = {
        budget: closed_loop_pool(args.missions, args.workers, budget)
        for budget in {"on": (True,), "off": (False,), "both": (True, False)}[args.budget]
    }
    if rounds:
        rounds += unit_rounds(data, first, args.reps, 2)
        res["rockit_fatrop_warm_ms"] = statistics.median(rounds)
        res["unit_rounds_ms"] = rounds
        print(
            f"unit (rockit + fatrop warm re-solve of Ex. 2a): median"
            f" {statistics.median(rounds):.3f} ms of {len(rounds)} rounds"
            f" ({', '.join(f'{r:.2f}' for r in rounds)} ms)"
        )
    unit_ms = res.get("rockit_fatrop_warm_ms", math.nan)
    for budget, row in rows.items():
        in_units(row, unit_ms)
        tag = "with the default replan budget" if budget else "without a replan budget"
        print_closed_loop(tag, row, unit_ms)
        res[f"closed_loop_pool_{'budget' if budget else 'no_budget'}"] = row
    if args.closed_loop_only:
        if args.json:
            Path(args.json).write_text(json.dumps(res, indent=1, default=str))
        return
    t = time.perf_counter()
    bvp = solve_indirect(data, seed=first)
    res["solve_bvp_seeded_ms"] = 1e3 * (time.perf_counter() - t)
    res["solve_bvp_status"] = bvp.status
    for compiled, tag in ((False, ""), (True, "_compiled")):
        res.update({f"closed_loop{tag}_{k}": v for k, v in closed_loop_replans(compiled).items()})
        off = closed_loop_replans(compiled, "off")  # without the turn term (solver.turn_rate)
        res.update({f"closed_loop_turn_off{tag}_{k}": v for k, v in off.items()})
    print("Ex. 2a, N = 50, one obstacle (medians, ms)")
    for key, value in res.items():
        print(f"  {key:34s} {value:.3f}" if isinstance(value, float) else f"  {key:34s} {value}")
    if "rockit_fatrop_warm_ms" in res:
        for tag in ("", "_compiled"):
            for loop in ("closed_loop", "closed_loop_turn_off"):
                ratio = res["rockit_fatrop_warm_ms"] / res[f"{loop}{tag}_median_warm_replan_ms"]
                print(f"  ratio rockit+fatrop warm / our {loop} warm replan{tag}: {ratio:.2f}")
    if args.cold:
        with functions(compiled=False):
            res["cold"] = cold_plans(args.missions)
        print_cold(res["cold"], res.get("rockit_fatrop_warm_ms", math.nan))
    if not args.quick:
        with functions(compiled=False):  # one-off plans: what a fresh machine does
            rows_n = scaling_in_n(data)
            rows_m = scaling_in_m(data)
        for name, rows, (lo, hi) in (("N", rows_n, (100, 800)), ("m", rows_m, (4, 32))):
            same = sum(r["same_optimum_as_ipopt"] for r in rows.values())
            print(
                f"open-loop plan time vs {name}:",
                {k: round(r["ms"], 2) for k, r in rows.items()},
                f"slope {lo}->{hi}: {slope(rows, lo, hi):.2f};",
                "all succeeded" if all(r["success"] for r in rows.values()) else "FAILURES",
                f"| same optimum as IPOPT: {same} of {len(rows)} | solved by:",
                sorted({r["solver"] for r in rows.values()}),
            )
        res["scaling_n"], res["scaling_m"] = rows_n, rows_m
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1, default=str))


if __name__ == "__main__":
    main()
