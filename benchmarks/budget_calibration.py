"""Calibrate the work units of the replan budget (pursuit_ocp.planning.budget).

Usage: ``PURSUIT_OCP_JIT=0 python benchmarks/budget_calibration.py [--n 40] [--workers 2]``

Flies ``--n`` hard missions (:func:`pursuit_ocp.testing.hard_mission`, seeds 0..n-1)
closed loop with a budget that never binds (``controller.replan_budget: 1e6`` on the
work clock, so every solve is counted and IPOPT is the interruptible build the budget
uses), and fits every replan after the first plan by non-negative least squares:

    replan_time_s ~ u * newton_fgh_units + f * newton_f_units + k * newton_factorizations
                    + h * newton_held + a * ipopt_iterations + b * newton_solves
                    + c * ipopt_solves + e * batches + g * guesses + d * replans

(what Newton's method evaluated, :class:`pursuit_ocp.solvers.work.Evaluations`: its
evaluations priced by their size, :func:`pursuit_ocp.solvers.work.prices`), with ``d`` the
median time of a replan outside its solver calls (prediction, problem, checks, the
search's own work) and the rest fitted.

It prints the fitted seconds, the constants of ``planning/budget.py`` and
``solvers/work.py`` they give (``UNIT_TIME_S = u``, ``F_UNITS`` times ``f / u``,
``IPOPT_ITERATION_UNITS = a / u``, ...), and how well the work units predict the
measured time: the ratio measured / predicted (p10, p50, p90, max) over replans, for
the fit and for the constants now in the modules, and the modules' ratio separately
over the short replans and the long ones (the tenth with the most work units: failing
Newton solves, long line searches, failovers). On an honest work clock the two agree:
a budget a long replan spends then takes the time it says.

On a loaded machine the joint fit drifts (the fixed costs trade off against ``u``, even
to ``u = 0``), so it also measures both sides of ``REPLAN_UNITS`` on the same replans,
those that made exactly one Newton solve and nothing else (most: a warm start that
converged): the median time outside the solve, over the median time of a unit in the
solve (``solve_time_s`` over the solve's work units). The load cancels in the
ratio (the line to quote). Run it with ``PURSUIT_OCP_JIT=0`` (the unit is a
virtual-machine evaluation of a Newton step's derivatives), preferably with
``--workers 1`` on a shared machine.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from scipy.optimize import nnls

from pursuit_ocp import run_mission, scenario_from_dict
from pursuit_ocp.planning import budget as bm
from pursuit_ocp.solvers import work as wm
from pursuit_ocp.testing import hard_mission_dict

KEYS = (
    "newton_fgh_units",
    "newton_f_units",
    "newton_factorizations",
    "newton_held",
    "ipopt_iterations",
    "newton_solves",
    "ipopt_solves",
    "batches",
    "guesses",
    "replans",
)
NAMES = (
    "UNIT_TIME_S",
    "F_UNITS",
    "FACTOR_UNITS",
    "HELD_UNITS",
    "IPOPT_ITERATION_UNITS",
    "NEWTON_SOLVE_UNITS",
    "IPOPT_SOLVE_UNITS",
    "BATCH_UNITS",
    "GUESS_UNITS",
    "REPLAN_UNITS",
)


def fly(seed: int) -> list[dict[str, Any]]:
    """The replans after the first plan of one hard mission, with an unbinding budget."""
    raw = hard_mission_dict(seed)
    raw["controller"] = {
        **raw.get("controller", {}),
        "replan_budget": 1e6,
        "replan_budget_max": None,
        "budget_clock": "work",
    }
    mission = run_mission(scenario_from_dict(raw))
    first = mission.replans[0]["t"]
    rows = []
    for r in mission.replans:
        if r["t"] > first and r["work"] is not None:
            rows.append(
                {"seed": seed, "time": r["replan_time_s"], "solve": r["solve_time_s"], **r["work"]}
            )
    return rows


def module_units(row: dict[str, Any]) -> float:
    """The work units the modules' constants give a replan's counts."""
    return (
        row["newton_fgh_units"]
        + row["newton_f_units"]
        + wm.FACTOR_UNITS * row["newton_factorizations"]
        + wm.HELD_UNITS * row["newton_held"]
        + bm.IPOPT_ITERATION_UNITS * row["ipopt_iterations"]
        + bm.NEWTON_SOLVE_UNITS * row["newton_solves"]
        + bm.IPOPT_SOLVE_UNITS * row["ipopt_solves"]
        + bm.BATCH_UNITS * row["batches"]
        + bm.GUESS_UNITS * row["guesses"]
        + bm.REPLAN_UNITS * row["replans"]
    )


def quality(measured: np.ndarray, predicted: np.ndarray) -> str:
    r = measured / np.maximum(predicted, 1e-12)
    p10, p50, p90 = np.percentile(r, [10, 50, 90])
    return f"measured/predicted p10 {p10:.2f}, p50 {p50:.2f}, p90 {p90:.2f}, max {r.max():.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [row for rows in pool.map(fly, range(args.n)) for row in rows]
    A = np.array([[row[k] for k in KEYS] for row in rows], dtype=float)
    y = np.array([row["time"] for row in rows])
    # The replan's fixed cost is measured directly (time outside the solver calls), the
    # solves' shares fitted to the rest.
    overhead = float(np.median([row["time"] - row["solve"] for row in rows]))
    coef, _ = nnls(A[:, :-1], y - overhead)
    coef = np.append(coef, overhead)
    u = coef[0]
    print(f"{len(rows)} replans of {args.n} hard missions; seconds per count:")
    for key, c in zip(KEYS, coef):
        print(f"  {key:18s} {c * 1e6:9.2f} us")
    print("constants (planning/budget.py, solvers/work.py):")
    print(f"  UNIT_TIME_S = {u:.3g}")
    for name, c in zip(NAMES[1:], coef[1:]):
        scale = wm.F_UNITS if name == "F_UNITS" else 1.0  # f_units are priced already
        print(f"  {name} = {scale * c / u:.3g}" if u > 0 else f"  {name}: n/a (u fitted 0)")
    print(f"  fit:    {quality(y, A @ coef)}")
    units = np.array([module_units(row) for row in rows])
    current = units * bm.UNIT_TIME_S
    print(f"  module: {quality(y, current)}")
    long = units >= np.percentile(units, 90)
    print(f"  module, short replans ({(~long).sum()}): {quality(y[~long], current[~long])}")
    print(
        f"  module, long replans ({long.sum()}, >= {units[long].min():.0f} units): "
        f"{quality(y[long], current[long])}"
    )
    print(single_solve_line(rows))


def single_solve_line(rows: list[dict[str, Any]]) -> str:
    """``REPLAN_UNITS`` measured on the replans with exactly one Newton solve (see the
    module)."""
    one = [r for r in rows if r["newton_solves"] == 1 and r["ipopt_solves"] == 0]
    if not one:
        return "single-solve replans: none"
    outside = float(np.median([r["time"] - r["solve"] for r in one]))
    fixed = bm.REPLAN_UNITS + bm.BATCH_UNITS + bm.GUESS_UNITS  # outside the solve, charged
    unit = float(np.median([r["solve"] / (module_units(r) - fixed) for r in one]))
    steps = np.median([r["newton_steps"] for r in one])
    return (
        f"single-solve replans: {len(one)} (steps p50 {steps:.0f}); outside the solve p50 "
        f"{outside * 1e3:.3f} ms, a unit in the solve p50 {unit * 1e6:.1f} us: "
        f"REPLAN_UNITS + BATCH_UNITS + GUESS_UNITS = {outside / unit:.1f} (now {fixed:.1f})"
    )


if __name__ == "__main__":
    main()
