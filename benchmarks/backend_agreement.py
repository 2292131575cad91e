"""Do the back ends find the same optimum? Every shipped scenario, planned open loop.

For each scenario in ``scenarios/``: the whole multi-start plan with the
default back end (the Newton fast path, failing over to IPOPT start by start)
and with IPOPT alone; prints both best costs, their relative difference and
the wall times (second call: built solvers reused), then how the default's
starts were solved (by Newton, or handed to IPOPT and why).

Usage: python benchmarks/backend_agreement.py [--backend newton] [--reference ipopt]
"""

from __future__ import annotations

import argparse
import collections
import time
from pathlib import Path

from pursuit_ocp import load_scenario, plan_direct, problem_from_scenario
from pursuit_ocp.planning.plan import solver_kwargs

ROOT = Path(__file__).resolve().parents[1]


def timed_plan(data, kwargs):
    plan_direct(data, **kwargs)  # builds the solvers
    t = time.perf_counter()
    result = plan_direct(data, **kwargs)
    return result, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backend", default="newton")
    ap.add_argument("--reference", default="ipopt")
    args = ap.parse_args()
    how = collections.Counter()
    worst = 0.0
    totals = [0.0, 0.0]
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        scenario = load_scenario(path)
        data = problem_from_scenario(scenario)
        kwargs = solver_kwargs(scenario.solver)
        fast, t_fast = timed_plan(data, {**kwargs, "backend": args.backend})
        ref, t_ref = timed_plan(data, {**kwargs, "backend": args.reference})
        rel = abs(fast.cost - ref.cost) / max(1.0, abs(ref.cost))
        worst = max(worst, rel)
        totals[0] += t_fast
        totals[1] += t_ref
        for raw in fast.starts:
            how[raw.failover or f"solved by {raw.solver}"] += 1
        print(
            f"{path.stem:32s} {args.backend} {fast.cost:12.6f} {1e3 * t_fast:7.1f} ms | "
            f"{args.reference} {ref.cost:12.6f} {1e3 * t_ref:7.1f} ms | rel diff {rel:.1e}"
        )
    print(
        f"largest relative cost difference {worst:.1e}; total {totals[0]:.2f} s vs "
        f"{totals[1]:.2f} s ({totals[1] / totals[0]:.2f}x)"
    )
    print("starts of the", args.backend, "plans:", dict(how.most_common()))


if __name__ == "__main__":
    main()
