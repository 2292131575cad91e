"""Paper Table II in closed loop: Ex. 3a at velocity barriers 1.8, 1.2 and 0.8 m/s.

Usage: ``python benchmarks/table2_closed_loop.py [--seeds 5] [--open-loop]``

Flies scenarios/ex3a-closed-loop-{18,12,08}.yaml with the shrinking-horizon
controller for several robot seeds (sensor noise draws), prints RMSTE, CE,
MSM to each obstacle, PV and the outcome of every run, the per-barrier means,
and whether a lower barrier gives a lower CE among the runs without a margin
violation (the paper's observation under Table II). With ``--open-loop`` the
open-loop plans of the same scenarios are listed too.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from pursuit_ocp import compute_metrics, load_scenario, plan
from pursuit_ocp.mission.loop import run_mission

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
BARRIERS = (("18", 1.8), ("12", 1.2), ("08", 0.8))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--open-loop", action="store_true")
    args = ap.parse_args()
    print(
        f"{'v_max':>5} {'seed':>4} {'RMSTE':>6} {'CE':>6} {'MSM-st':>6} {'MSM-mv':>6} "
        f"{'PV':>5} {'fallb':>5}  outcome"
    )
    summary = {}
    for tag, v_max in BARRIERS:
        base = load_scenario(SCENARIOS / f"ex3a-closed-loop-{tag}.yaml")
        if args.open_loop:
            res = plan(base)
            m = compute_metrics(res.trajectory, base)
            print(
                f"{v_max:5.1f} {'open':>4} {m.rmste:6.3f} {m.ce:6.3f} {m.msm['static']:6.3f} "
                f"{m.msm['moving']:6.3f} {m.pv:5.2f} {'':>5}  "
                f"{'margin_violated' if m.margin_violations else 'ok'} (open-loop plan)"
            )
        rows = []
        for seed in range(args.seeds):
            sc = dataclasses.replace(base, robot=dataclasses.replace(base.robot, seed=seed))
            mission = run_mission(sc)
            m = mission.metrics
            fb = sum(r["fallback"] for r in mission.replans)
            rows.append((m.rmste, m.ce, m.msm["static"], m.msm["moving"], m.pv, mission.outcome))
            print(
                f"{v_max:5.1f} {seed:4d} {m.rmste:6.3f} {m.ce:6.3f} {m.msm['static']:6.3f} "
                f"{m.msm['moving']:6.3f} {m.pv:5.2f} {fb:5d}  {mission.outcome}",
                flush=True,
            )
        summary[v_max] = rows
    print("\nmeans over seeds (all runs | runs without margin violation)")
    safe_ce = {}
    for v_max, rows in summary.items():
        arr = np.array([r[:5] for r in rows])
        safe = np.array([r[:5] for r in rows if r[5] != "margin_violated"]).reshape(-1, 5)
        safe_ce[v_max] = safe[:, 1].mean() if len(safe) else float("nan")
        print(
            f"v_max {v_max:.1f}: RMSTE {arr[:, 0].mean():.3f}, CE {arr[:, 1].mean():.3f}, "
            f"MSM-static {arr[:, 2].min():.3f} (min), MSM-moving {arr[:, 3].min():.3f} (min); "
            f"{len(safe)}/{len(rows)} without violation, their CE {safe_ce[v_max]:.3f}"
        )
    ces = [safe_ce[v] for _, v in BARRIERS if np.isfinite(safe_ce[v])]
    lower = all(a > b for a, b in zip(ces, ces[1:]))
    print(f"lower barrier -> lower CE (collision-free runs): {'yes' if lower else 'no'}")


if __name__ == "__main__":
    main()
