"""Do our measurements reproduce the paper's qualitative claims of Sec. 5.3?

Usage: ``python benchmarks/claims.py [--out claims.md] [--seed 0]``

Ex. 6 (scenarios/ex6-strategy-comparison.yaml, Fig. 9) is evaluated twice: the
open-loop plans of every method on the true motion laws (what Fig. 9(a) shows,
"the trajectories planned by the different methods") and the closed loop of
``pursuit-compare`` (same robot, seed and predictions). The laboratory
experiment (scenarios/lab-experiment.yaml, Figs. 10-11) is closed loop, as in
the paper. Prints, and with ``--out`` writes, a markdown table claim by claim.

Measures (on each method's trajectory, against the true target):

* ``t50`` -- first time the tracking error is at most half its initial value, s;
* ``swings`` -- reversals of ``v^2`` of at least 10 % of its peak (hysteresis):
  the "noise" of the CE curve; ``rebound`` -- total rise of the tracking error
  while it is above the interception radius, m: the "noise" of the error curve;
* ``cv`` -- coefficient of variation of ``v^2`` over the middle 80 % of the
  mission (0 = constant CE rate); ``peak`` -- max ``v^2``, m^2/s^2;
* ``w_rms`` -- RMS angular rate, rad/s; ``a_rms`` -- :func:`comfort_metrics`' RMS acceleration.

The matched-error check re-flies ICQO with its effort weight ``w_u`` bisected
(log scale) until its RMSTE is within 2 % of the log barrier's, then compares CE.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from pursuit_ocp import compute_metrics, load_scenario
from pursuit_ocp.planning.baselines import METHODS, make_planner
from pursuit_ocp.compare import closed_loop_scenario, comfort_metrics, compare
from pursuit_ocp.mission.loop import run_mission
from pursuit_ocp.model.problem import problem_from_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
LB, APF, DP, RG, ICQO = METHODS
SHORT = dict(zip(METHODS, ("LB", "APF", "DP", "RG", "ICQO")))


def measures(traj, scenario) -> dict:
    """The measures of the module docstring, plus the contract metrics, of one trajectory."""
    m = compute_metrics(traj, scenario)
    g = np.linspace(traj.t[0], traj.t[-1], 2001)
    s = traj.sample(g)
    q = scenario.target.motion.position(g)
    err = np.hypot(s["x"] - q[:, 0], s["y"] - q[:, 1])
    v2 = s["v"] ** 2
    t50 = float(g[np.argmax(err <= 0.5 * err[0])])
    above = err[:-1] > scenario.mission.intercept_radius
    rebound = float(np.sum(np.maximum(np.diff(err), 0.0)[above]))
    mid = (g > g[0] + 0.1 * (g[-1] - g[0])) & (g < g[-1] - 0.1 * (g[-1] - g[0]))
    omega = np.diff(np.unwrap(traj.theta)) / np.diff(traj.t)
    dt = np.diff(traj.t)
    return {
        "rmste": m.rmste,
        "ce": m.ce,
        "msm": min(m.msm.values()),
        "margin": min(o.margin for o in scenario.obstacles),
        "t50": t50,
        "swings": _swings(v2, 0.1 * float(v2.max())),
        "rebound": rebound,
        "cv": float(np.std(v2[mid]) / max(np.mean(v2[mid]), 1e-12)),
        "peak": float(v2.max()),
        "ce_rate": m.ce / (traj.t[-1] - traj.t[0]),
        "w_rms": math.sqrt(float(np.sum(omega**2 * dt) / np.sum(dt))),
        "a_rms": comfort_metrics(traj).rms_acceleration,
    }


def _swings(x: np.ndarray, delta: float) -> int:
    """Direction reversals of ``x`` whose swing is at least ``delta`` (zig-zag count)."""
    count, direction, extreme = 0, 0, float(x[0])
    for value in map(float, x[1:]):
        if direction == 0:
            if abs(value - extreme) >= delta:
                direction, extreme = (1 if value > extreme else -1), value
        elif direction * (value - extreme) > 0:
            extreme = value  # still rising (falling): a new extreme
        elif abs(value - extreme) >= delta:
            count, direction, extreme = count + 1, -direction, value
    return count


def ex6_claims(r: dict) -> list[tuple[str, str, list]]:
    """``(claim, measured, checks)`` for Fig. 9, from ``method -> measures``; ``checks``
    are the claim's parts (all true: reproduced; some: partly)."""
    others = lambda m: [k for k in r if k != m]  # noqa: E731
    rows = []
    ok = [v["msm"] >= v["margin"] for v in r.values()]
    rows.append(
        (
            "All methods keep the MSM (0.5 m)",
            ", ".join(f"{SHORT[k]} {v['msm']:.2f}" for k, v in r.items()) + " m",
            ok,
        )
    )
    ok = [
        all(r[APF]["swings"] > r[k]["swings"] for k in others(APF)),
        all(r[APF]["rebound"] > r[k]["rebound"] for k in others(APF)),
    ]
    rows.append(
        (
            "APF path oscillates: noise in tracking error and CE",
            "v^2 swings: "
            + ", ".join(f"{SHORT[k]} {v['swings']}" for k, v in r.items())
            + "; error rebound (m): "
            + ", ".join(f"{SHORT[k]} {v['rebound']:.3f}" for k, v in r.items()),
            ok,
        )
    )
    fastest = min(v["t50"] for v in r.values())
    rank = sorted(r, key=lambda k: -r[k]["ce"]).index(RG) + 1
    ok = [r[RG]["t50"] <= 1.1 * fastest, rank == 1]
    rows.append(
        (
            "RG converges fast, at a very high CE",
            "t50: "
            + ", ".join(f"{SHORT[k]} {v['t50']:.2f}" for k, v in r.items())
            + f" s; RG CE {r[RG]['ce']:.2f} is rank {rank} of {len(r)} (CE: "
            + ", ".join(f"{SHORT[k]} {v['ce']:.2f}" for k, v in r.items())
            + ")",
            ok,
        )
    )
    slowest = max(r, key=lambda k: r[k]["t50"]) == DP
    flattest = min(r, key=lambda k: r[k]["cv"]) == DP
    higher = r[DP]["ce_rate"] > np.mean([r[k]["ce_rate"] for k in others(DP)])
    rows.append(
        (
            "DP converges slowest, with a constant CE rate higher than the others' average",
            f"DP t50 {r[DP]['t50']:.2f} s (slowest: {'yes' if slowest else 'no'}); v^2 CV: "
            + ", ".join(f"{SHORT[k]} {v['cv']:.2f}" for k, v in r.items())
            + f"; DP mean CE rate {r[DP]['ce_rate']:.2f} vs others' "
            f"{np.mean([r[k]['ce_rate'] for k in others(DP)]):.2f} m^2/s^2",
            [slowest, flattest, higher],
        )
    )
    below = sum(r[LB]["peak"] < r[k]["peak"] for k in others(LB))
    ok = [abs(r[LB]["t50"] - r[RG]["t50"]) <= 0.15 * r[RG]["t50"], below >= 3]
    rows.append(
        (
            "Log barrier: convergence comparable to RG; lower CE peak than most",
            f"t50 LB {r[LB]['t50']:.2f} vs RG {r[RG]['t50']:.2f} s; peak v^2: "
            + ", ".join(f"{SHORT[k]} {v['peak']:.2f}" for k, v in r.items())
            + f" (LB below {below} of {len(r) - 1})",
            ok,
        )
    )
    return rows


def _verdict(checks) -> str:
    if all(checks):
        return "yes"
    return f"partly ({sum(checks)} of {len(checks)})" if any(checks) else "no"


def matched_icqo(scenario, target_rmste: float, lo=0.02, hi=50.0, rtol=0.02, iters=9):
    """ICQO re-flown with w_u bisected (log scale) to the log barrier's RMSTE."""
    best = None
    for _ in range(iters):
        w_u = math.sqrt(lo * hi)
        mission = run_mission(scenario, planner=make_planner(ICQO, scenario, w_u=w_u))
        rm = mission.metrics.rmste
        if best is None or abs(rm - target_rmste) < abs(best[1].metrics.rmste - target_rmste):
            best = (w_u, mission)
        if abs(rm - target_rmste) <= rtol * target_rmste:
            break
        lo, hi = (w_u, hi) if rm < target_rmste else (lo, w_u)  # higher w_u: slower
    return best


def lab_claims(r: dict, matched) -> list[tuple[str, str, list]]:
    """``(claim, measured, checks)`` for Figs. 10-11 (log barrier vs ICQO)."""
    lb, qo = r[LB], r[ICQO]
    similar = abs(lb["rmste"] - qo["rmste"]) <= 0.1 * lb["rmste"]
    rows = [
        (
            "LB and ICQO: similar tracking error; LB spends less CE (default weights, w_u = w_v)",
            f"RMSTE LB {lb['rmste']:.3f} vs ICQO {qo['rmste']:.3f} m; CE LB {lb['ce']:.3f} vs "
            f"ICQO {qo['ce']:.3f} m^2/s",
            [similar, lb["ce"] < qo["ce"]],
        )
    ]
    w_u, mission = matched
    mm = mission.metrics
    rows.append(
        (
            "LB spends less CE than ICQO at matched tracking error",
            f"ICQO w_u = {w_u:.3g}: RMSTE {mm.rmste:.3f} (LB {lb['rmste']:.3f}) m, CE "
            f"{mm.ce:.3f} vs LB {lb['ce']:.3f} m^2/s",
            [mm.ce > lb["ce"]],
        )
    )
    rows.append(
        (
            "LB smoother than ICQO (Fig. 11: acceleration, angular rate)",
            f"rms accel LB {lb['a_rms']:.2f} vs ICQO {qo['a_rms']:.2f} m/s^2; rms angular "
            f"rate LB {lb['w_rms']:.2f} vs ICQO {qo['w_rms']:.2f} rad/s",
            [lb["a_rms"] < qo["a_rms"], lb["w_rms"] < qo["w_rms"]],
        )
    )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the markdown table here")
    ap.add_argument("--seed", type=int, help="robot seed (default: the scenarios')")
    args = ap.parse_args()

    ex6 = load_scenario(SCENARIOS / "ex6-strategy-comparison.yaml")
    data = problem_from_scenario(ex6)
    open_loop = {k: measures(make_planner(k, ex6)(data).trajectory, ex6) for k in METHODS}
    closed = compare(closed_loop_scenario(ex6, args.seed))
    closed_m = {k: measures(run.mission.executed, ex6) for k, run in closed.runs.items()}

    lab = closed_loop_scenario(load_scenario(SCENARIOS / "lab-experiment.yaml"), args.seed)
    lab_runs = compare(lab, (LB, ICQO))
    lab_m = {k: measures(run.mission.executed, lab) for k, run in lab_runs.runs.items()}
    matched = matched_icqo(lab, lab_m[LB]["rmste"])

    lines = [
        "| # | Claim (paper Sec. 5.3) | Where | Measured | Reproduced? |",
        "|---|---|---|---|---|",
    ]
    n = 0
    for where, rows in (
        ("Ex. 6, open-loop plans", ex6_claims(open_loop)),
        ("Ex. 6, closed loop", ex6_claims(closed_m)),
        ("Lab, closed loop", lab_claims(lab_m, matched)),
    ):
        for claim, measured, ok in rows:
            n += 1
            lines.append(f"| {n} | {claim} | {where} | {measured} | {_verdict(ok)} |")
    table = "\n".join(lines)
    print(table)
    print("\nper-method measures (Ex. 6 open loop / closed loop / lab):")
    for title, r in (("ex6 open", open_loop), ("ex6 closed", closed_m), ("lab", lab_m)):
        for k, v in r.items():
            print(f"  {title:10s} {k:17s} " + " ".join(f"{a} {b:.3g}" for a, b in v.items()))
    if args.out:
        Path(args.out).write_text(table + "\n")


if __name__ == "__main__":
    main()
