"""Sweep scaling: the same closed-loop sweep with 1 and with 2 local workers.

Acceptance (issue 6): 2 workers at least 1.5x as fast as 1, and every point
with the same metrics in both runs. Each run starts from an empty store and
includes starting the workers. The machine's load average is printed before
and after each run: other processes on the machine take cores too. So the
run also measures, with a pure-CPU loop in 1 and in N spawned processes, the
speed-up the machine could give at that moment ("available"), and reports
the sweep's speed-up against it (parallel efficiency).

    python benchmarks/sweep_scaling.py [--sweep sweeps/ex3a-closed-loop-scaling.yaml]
                                       [--workers 1 2] [--repeat 1]
"""

from __future__ import annotations

import argparse
import multiprocessing
import sqlite3
import sys
import tempfile
import time
from pathlib import Path

from pursuit_ocp.sweeps.spec import load_sweep
from pursuit_ocp.sweeps.runner import run_sweep

ROOT = Path(__file__).resolve().parents[1]
METRICS = ("rmste", "ce", "pv", "final_miss")


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def _burn(n: int) -> float:
    s = 0
    for i in range(n):
        s += i * i
    return s


def available_speedup(workers: int, n: int = 6_000_000) -> float:
    """Throughput of ``workers`` CPU-bound processes relative to one, right now."""
    ctx = multiprocessing.get_context("spawn")
    times = []
    for k in (1, workers):
        with ctx.Pool(k) as pool:
            pool.map(_burn, [1000] * k)  # processes started
            t = time.perf_counter()
            pool.map(_burn, [n] * k)
            times.append(time.perf_counter() - t)
    return workers * times[0] / times[1]


def results(store: Path) -> dict:
    with sqlite3.connect(store) as db:
        return {
            k: (s, o, m)
            for k, s, o, m in db.execute("SELECT key, status, outcome, metrics FROM points")
        }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sweep", default=str(ROOT / "sweeps" / "ex3a-closed-loop-scaling.yaml"))
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--repeat", type=int, default=1, help="runs per worker count (best kept)")
    args = p.parse_args()
    sweep = load_sweep(args.sweep)
    print(
        f"{sweep.name}: {len(sweep.points)} points, base {sweep.base_path.name} "
        f"({sweep.base.controller.mode}, N = {sweep.base.solver.nodes})"
    )
    top = max(args.workers)
    free = [available_speedup(top)]
    print(
        f"  available speed-up with {top} processes (pure-CPU loop): {free[0]:.2f}x "
        f"(load average {loadavg()})",
        flush=True,
    )
    best, stores = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeat):
            for n in args.workers:
                store = Path(tmp) / f"w{n}-{rep}.sqlite"
                before = loadavg()
                run = run_sweep(sweep, store, workers=n)
                print(
                    f"  workers {n}: {run.wall_time_s:6.1f} s for {run.done}/{run.total} "
                    f"done, {run.failed} failed (load average before {before}, "
                    f"after {loadavg()})",
                    flush=True,
                )
                if n not in best or run.wall_time_s < best[n]:
                    best[n], stores[n] = run.wall_time_s, store
        ref = results(stores[args.workers[0]])
        same = True
        for n in args.workers[1:]:
            other = results(stores[n])
            diff = [k for k in ref if ref[k] != other.get(k)]
            same &= not diff
            print(
                f"  workers {n} vs {args.workers[0]}: {len(ref) - len(diff)}/{len(ref)} "
                f"points with identical status, outcome and metrics ({', '.join(METRICS)}, "
                f"msm, ...)"
            )
    base = best[args.workers[0]]
    ok = same
    free.append(available_speedup(top))
    print(
        f"  available speed-up with {top} processes after the runs: {free[1]:.2f}x "
        f"(load average {loadavg()})"
    )
    for n in args.workers[1:]:
        speedup = base / best[n]
        print(
            f"  speed-up with {n} workers: {speedup:.2f}x"
            + (
                f" (parallel efficiency against the mean available: "
                f"{speedup / (sum(free) / 2):.0%})"
                if n == top
                else ""
            )
        )
        ok &= n != 2 or speedup >= 1.5
    print("PASS" if ok else "FAIL", "(2 workers >= 1.5x, same metrics)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
