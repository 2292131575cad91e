"""Convergence order of the direct transcription, against the indirect (PMP) solution.

For each scenario the indirect method is solved at a tight tolerance (``solve_bvp`` tol
1e-8, adaptive mesh) and taken as the reference for the continuous problem. The direct
transcription is then solved at N = 25 ... 800, each warm-started from the reference path
sampled at its nodes (so every N lands in the same local optimum), and compared with it:

* ``pos_dense``: max over a dense grid of |p_N(t) - p_ref(t)|, the plan read as its exact
  straight segments;
* ``pos_nodes``: the same at the nodes only;
* ``|dJ|``: |J_N - J_ref|, J_N the transcription's own (midpoint-rule) cost.

The observed order is log2 of the ratio of successive errors (N doubles each row) and a
least-squares slope of log(error) against log(h) over all N.

``stops`` counts intervals where the plan has ``v_k = 0`` while the reference still moves
(speed > 1e-3 m/s at the interval's midpoint). With controls in polar form (v >= 0,
theta free) a stopped interval whose heading points backwards is a KKT point of the NLP
(moving would go the wrong way), so IPOPT can end there; near the start of a waiting phase
this shortens the last moving interval and adds an O(h^2)-sized position error with a
grid-dependent constant, which makes the successive position orders of a scenario with
waiting erratic at the finest N (its cost error keeps order 2).

Usage::

    PYTHONPATH=. python benchmarks/convergence_order.py [--plot out.png] [--nodes 25 50 ...]
        [--backend auto|ipopt|fatrop|sqp]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from pursuit_ocp import load_scenario  # noqa: E402
from pursuit_ocp.solvers.bvp import solve_indirect  # noqa: E402
from pursuit_ocp.planning.initial import guess_from_path  # noqa: E402
from pursuit_ocp.planning.multistart import plan_direct  # noqa: E402
from pursuit_ocp.model.problem import ProblemData, problem_from_scenario  # noqa: E402

from pursuit_ocp.testing import random_scenario  # noqa: E402

NODES = (25, 50, 100, 200, 400, 800)
#: NLP back end of the direct plans (``--backend``; "auto" is plan_direct's default).
BACKEND = "auto"
SCENARIOS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenarios")


def ex2a() -> ProblemData:
    return problem_from_scenario(load_scenario(os.path.join(SCENARIOS, "ex2a-transverse.yaml")))


def scenarios():
    yield "ex2a", ex2a()
    for seed in (0, 1):  # random1 waits (v = 0) on part of its horizon
        yield f"random{seed}", problem_from_scenario(random_scenario(np.random.default_rng(seed)))


def reference(data: ProblemData):
    """The indirect solution at tol 1e-8, seeded from the best direct optimum (N = 200)."""
    coarse = plan_direct(data, nodes=50, backend=BACKEND)
    tc = coarse.trajectory.t
    tf = np.linspace(data.t0, data.t_final, 201)
    X = np.vstack([np.interp(tf, tc, coarse.trajectory.x), np.interp(tf, tc, coarse.trajectory.y)])
    seed = plan_direct(
        data, nodes=200, backend=BACKEND, initial_guesses=(guess_from_path(X, tf[1] - tf[0], "r"),)
    )
    ref = solve_indirect(data, seed=seed, tol=1e-8, max_nodes=200000)
    if not ref.success:
        raise RuntimeError(f"reference failed: {ref.status}: {ref.message}")
    return ref


def orders(errors: np.ndarray, hs: np.ndarray):
    """Successive log2 ratios and the least-squares slope of log(error) on log(h)."""
    successive = np.log2(errors[:-1] / errors[1:])
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    return successive, slope


def study(name: str, data: ProblemData, nodes):
    t0 = time.perf_counter()
    ref = reference(data)
    sol = ref.bvp
    span = data.t_final - data.t0
    t_dense = np.linspace(data.t0, data.t_final, 20001)
    tr = ref.trajectory
    waiting = float(np.sum(np.diff(tr.t)[tr.v[:-1] == 0.0]) / span)
    rows = []
    for N in nodes:
        tn = np.linspace(data.t0, data.t_final, N + 1)
        X = sol.sol(tn)[0:2]
        plan = plan_direct(
            data, nodes=N, backend=BACKEND, initial_guesses=(guess_from_path(X, span / N, "ref"),)
        )
        if not plan.success:
            raise RuntimeError(f"{name}: direct N={N} failed: {plan.message}")
        tt = np.union1d(t_dense, tn)
        s = plan.sample(tt)
        dp = np.column_stack([s["x"], s["y"]]) - sol.sol(tt)[0:2].T
        dense = float(np.max(np.hypot(dp[:, 0], dp[:, 1])))
        dn = plan.trajectory.positions - X.T
        at_nodes = float(np.max(np.hypot(dn[:, 0], dn[:, 1])))
        # Spurious stops: v_k = 0 (heading free) where the reference still moves.
        tm = 0.5 * (tn[1:] + tn[:-1])
        v_ref = np.interp(tm, tr.t, tr.v)
        stops = int(np.sum((plan.raw.V < 1e-6) & (v_ref > 1e-3)))
        rows.append((N, span / N, dense, at_nodes, abs(plan.cost - ref.cost), plan.cost, stops))
    return {
        "name": name,
        "ref": ref,
        "rows": rows,
        "waiting": waiting,
        "time_s": time.perf_counter() - t0,
    }


def print_table(res) -> None:
    rows = res["rows"]
    ref = res["ref"]
    hs = np.array([r[1] for r in rows])
    cols = {"pos_dense": 2, "pos_nodes": 3, "|dJ|": 4}
    print(
        f"\n== {res['name']}: J_ref = {ref.cost:.10f} (indirect, tol 1e-8, "
        f"{ref.mesh.size} mesh nodes); waits (v = 0) on {100 * res['waiting']:.0f} % "
        f"of the horizon; {res['time_s']:.1f} s"
    )
    print(
        f"{'N':>5} {'h':>8} | {'pos_dense':>10} {'ord':>5} | {'pos_nodes':>10} {'ord':>5} | "
        f"{'|dJ|':>10} {'ord':>5} | {'J_N':>14} {'stops':>5}"
    )
    succ = {k: orders(np.array([r[c] for r in rows]), hs) for k, c in cols.items()}
    for i, r in enumerate(rows):
        cells = []
        for k, c in cols.items():
            o = succ[k][0][i - 1] if i > 0 else float("nan")
            cells.append(f"{r[c]:10.3e} {o:5.2f}" if i > 0 else f"{r[c]:10.3e} {'':>5}")
        print(f"{r[0]:5d} {r[1]:8.5f} | " + " | ".join(cells) + f" | {r[5]:14.10f} {r[6]:5d}")
    print(
        f"{'least-squares slope':>16} | " + " | ".join(f"{'':>10} {succ[k][1]:5.2f}" for k in cols)
    )


def plot(results, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for i, res in enumerate(results):
        rows = res["rows"]
        h = np.array([r[1] for r in rows])
        c = f"C{i}"
        axes[0].loglog(h, [r[2] for r in rows], "o-", color=c, label=f"{res['name']} (dense)")
        axes[0].loglog(h, [r[3] for r in rows], "x--", color=c, label=f"{res['name']} (nodes)")
        axes[1].loglog(h, [r[4] for r in rows], "o-", color=c, label=res["name"])
    for ax, title in zip(axes, ("max position error (m)", "|J_N - J_ref|")):
        lo, hi = ax.get_xlim()
        hh = np.array([lo, hi])
        y0 = ax.get_lines()[0].get_ydata()[-1]
        x0 = ax.get_lines()[0].get_xdata()[-1]
        ax.loglog(hh, y0 * (hh / x0) ** 2, "k:", lw=1, label="slope 2")
        ax.set_xlabel("h = T / N (s)")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Direct transcription vs indirect reference (solve_bvp, tol 1e-8)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"\nplot written to {path}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plot", default=None, help="write a log-log plot to this PNG")
    ap.add_argument("--nodes", type=int, nargs="+", default=list(NODES))
    ap.add_argument(
        "--backend",
        default=BACKEND,
        help=f"NLP back end of the direct plans (plan_direct's backend); default {BACKEND}",
    )
    args = ap.parse_args(argv)
    globals()["BACKEND"] = args.backend
    results = [study(name, data, args.nodes) for name, data in scenarios()]
    for res in results:
        print_table(res)
    if args.plot:
        plot(results, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
