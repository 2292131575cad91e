"""The weight trends of paper Sec. 5.1 (Fig. 3), measured with one-at-a-time sweeps.

Paper, Sec. 5.1:

* a higher w_d lowers the RMS tracking error, at the cost of a higher CE;
* a higher w_v lowers CE and the peak velocity, but relaxes (lowers) the MSM;
* a higher w_b keeps a larger safety margin, but raises CE;
* the ratio w = w_d / w_v indicates CE better than w_d or w_v alone.

For each scenario, each weight is swept alone (the others at the scenario's
values) over a factor of 16 either way on a log grid, open loop, through
:func:`pursuit_ocp.sweeps.runner.run_sweep`; a trend agrees when the sign of the
Spearman rank correlation over the sweep is the stated one. The ratio claim
is checked on a w_d x w_v grid: |rho(CE, w_d / w_v)| against |rho(CE, w_d)|
and |rho(CE, w_v)|.

    python benchmarks/weight_trends.py [--workers 2] [--scenarios ex2a-transverse ...]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

from scipy.stats import spearmanr

from pursuit_ocp.sweeps.spec import sweep_from_dict
from pursuit_ocp.sweeps.runner import run_sweep
from pursuit_ocp.sweeps.export import sweep_rows

ROOT = Path(__file__).resolve().parents[1]
FACTORS = (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1, 2, 4, 8, 16)
#: (weight, metric, expected sign of the Spearman correlation, the paper's words)
TRENDS = (
    ("w_d", "rmste", -1, "higher w_d -> lower RMSTE"),
    ("w_d", "ce", +1, "higher w_d -> higher CE"),
    ("w_v", "ce", -1, "higher w_v -> lower CE"),
    ("w_v", "pv", -1, "higher w_v -> lower peak velocity"),
    ("w_v", "msm", -1, "higher w_v -> smaller margin (MSM)"),
    ("w_b", "msm", +1, "higher w_b -> larger margin (MSM)"),
    ("w_b", "ce", +1, "higher w_b -> higher CE"),
)


def weight_key(scenario, weight: str) -> str:
    """The dotted key of a weight (w_b: the first obstacle's steering weight)."""
    return f"obstacles.{scenario.obstacles[0].name}.w_b" if weight == "w_b" else f"weights.{weight}"


def run(name: str, grid: dict, base: Path, store: Path, workers: int) -> list[dict]:
    sweep = sweep_from_dict({"name": name, "base": str(base), "grid": grid})
    run_sweep(sweep, store, workers=workers)
    rows = [
        r
        for r in sweep_rows(sweep, store)
        if r["status"] == "done" and r["outcome"] != "solver_failed"
    ]
    for r in rows:
        msm = [r[c] for c in r if c.startswith("msm_") and r[c] is not None]
        r["msm"] = min(msm) if msm else math.nan
    return rows


def rho(x, y) -> float:
    value = spearmanr(x, y).statistic
    return float(value) if value == value else 0.0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", nargs="+", default=["ex2a-transverse", "ex6-strategy-comparison"])
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args()
    agree = total = 0
    table = []
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "trends.sqlite"
        for name in args.scenarios:
            base = ROOT / "scenarios" / f"{name}.yaml"
            sweep0 = sweep_from_dict({"base": str(base), "grid": {"weights.w_d": [1.0]}})
            sc = sweep0.base
            print(
                f"\n{name}: w_d = {sc.weights.w_d:g}, w_v = {sc.weights.w_v:g}, "
                f"w_b = {sc.obstacles[0].w_b:g} ({sc.obstacles[0].name}), "
                f"v_max = {sc.pursuer.v_max:g}; open loop, N = {sc.solver.nodes}"
            )
            values = {"w_d": sc.weights.w_d, "w_v": sc.weights.w_v, "w_b": sc.obstacles[0].w_b}
            rows = {}
            for weight, value in values.items():
                key = weight_key(sc, weight)
                rows[weight] = (
                    key,
                    run(
                        f"{name}-{weight}".lower(),
                        {key: [value * f for f in FACTORS]},
                        base,
                        store,
                        args.workers,
                    ),
                )
            for weight, metric, sign, words in TRENDS:
                key, rs = rows[weight]
                x, y = [r[key] for r in rs], [r[metric] for r in rs]
                r = rho(x, y)
                ok = r * sign > 0
                agree, total = agree + ok, total + 1
                numbers = " ".join(f"{v:.3g}" for v in y)
                print(
                    f"  {'agrees   ' if ok else 'DISAGREES'} {words:38s} rho = {r:+.2f}  "
                    f"{metric} over {weight} x {FACTORS[0]:g}..{FACTORS[-1]:g}: {numbers}"
                )
                table.append((name, words, r, ok, y[0], y[len(y) // 2], y[-1]))
            wd = [sc.weights.w_d * f for f in (1 / 8, 1 / 2, 1, 2, 8)]
            wv = [sc.weights.w_v * f for f in (1 / 8, 1 / 2, 1, 2, 8)]
            rs = run(
                f"{name}-ratio".lower(),
                {"weights.w_d": wd, "weights.w_v": wv},
                base,
                store,
                args.workers,
            )
            ce = [r["ce"] for r in rs]
            r_ratio = rho([r["weights.w_d"] / r["weights.w_v"] for r in rs], ce)
            r_d, r_v = (
                rho([r["weights.w_d"] for r in rs], ce),
                rho([r["weights.w_v"] for r in rs], ce),
            )
            ok = abs(r_ratio) > max(abs(r_d), abs(r_v))
            agree, total = agree + ok, total + 1
            print(
                f"  {'agrees   ' if ok else 'DISAGREES'} {'w_d / w_v indicates CE best':38s} "
                f"|rho(CE, w_d/w_v)| = {abs(r_ratio):.3f} vs |rho(CE, w_d)| = {abs(r_d):.3f}"
                f", |rho(CE, w_v)| = {abs(r_v):.3f} ({len(rs)} points)"
            )
            table.append((name, "w_d / w_v indicates CE best", r_ratio, ok, None, None, None))
    print(f"\n{agree} of {total} stated trends agree with the measurements.\n")
    print("| scenario | trend (paper Sec. 5.1) | Spearman rho | agrees | at x1/16 | x1 | x16 |")
    print("|---|---|---|---|---|---|---|")
    for name, words, r, ok, lo, mid, hi in table:
        cells = " | ".join("" if v is None else f"{v:.3g}" for v in (lo, mid, hi))
        print(f"| {name} | {words} | {r:+.2f} | {'yes' if ok else '**no**'} | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
