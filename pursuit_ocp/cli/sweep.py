"""``pursuit-sweep``: run a weight sweep into a SQLite store, export CSV and plots.

Prints a summary on stdout and a progress bar (points done, rate, time left)
on stderr. Exit codes: 0 every point of the sweep done (whatever its outcome);
1 some points failed or are still pending; 2 bad input or usage (sweep file,
store, scheduler; one line on stderr); 130 stopped by Ctrl-C (re-run to resume).
"""

from __future__ import annotations

import argparse
import collections
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence

from ..errors import ClusterError, ScenarioError, StoreError
from ..plotting import plot_pareto, plot_sweep_guideline
from ..sweeps.export import sweep_rows, write_csv
from ..sweeps.runner import run_sweep
from ..sweeps.spec import load_sweep
from ..viewer import sweep_page
from .common import OneLineParser, fail

if TYPE_CHECKING:
    from tqdm import tqdm

EXIT_INTERRUPTED = 130


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="pursuit-sweep",
        description=(
            "Run every point of a weight sweep (a base scenario and a grid of keys to vary) "
            "and store one row per point; re-running on the same store resumes."
        ),
    )
    p.add_argument("sweep", help="sweep YAML file (see docs/sweeps.md)")
    p.add_argument(
        "--store",
        required=True,
        metavar="RESULTS.sqlite",
        help="SQLite store of the results (created when missing)",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: the number of CPUs)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster, e.g. tcp://10.0.0.5:8786 (needs the 'distributed' extra)",
    )
    p.add_argument("--csv", metavar="OUT.csv", help="export one row per point here")
    p.add_argument(
        "--plot",
        metavar="OUT.png",
        help="draw the weight guideline (paper "
        "Fig. 3) here, and the RMSTE-CE Pareto front to OUT-pareto.png",
    )
    p.add_argument(
        "--html",
        metavar="OUT.html",
        help="write the RMSTE-CE Pareto front as a self-contained page here (hover a "
        "point for its weights, click it for its row)",
    )
    p.add_argument(
        "--plot-by",
        metavar="KEY",
        help="one line per value of this swept key "
        "in the guideline plot (default: the mean over the other keys)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        metavar="SECONDS",
        help="give up a point after this long (local pool; it is marked failed)",
    )
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="run points that failed in an earlier run once more",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    return p


def _fail(message: str) -> int:
    return fail("pursuit-sweep", message)


class _Bar:
    """The progress callback: a tqdm bar on stderr, made at the first call."""

    def __init__(self, name: str, enabled: bool):
        self.name, self.enabled = name, enabled
        self.bar: Optional["tqdm[Any]"] = None

    def __call__(self, state) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=state.total,
                initial=state.initial,
                desc=self.name,
                unit="pt",
                file=sys.stderr,
                dynamic_ncols=True,
                smoothing=0.1,
            )
            return
        self.bar.update(state.finished - self.bar.n)
        if state.failed:
            self.bar.set_postfix(failed=state.failed, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _summary(sweep, run, rows) -> str:
    outcomes = collections.Counter(r["outcome"] for r in rows if r["status"] == "done")
    text = ", ".join(f"{n} {o}" for o, n in sorted(outcomes.items())) or "no outcomes yet"
    lines = [
        f"{sweep.name}: {run.total} points, {run.done} done, {run.failed} failed, "
        f"{run.pending} pending ({text})",
        f"  this run: {run.ran} points in {run.wall_time_s:.1f} s on {run.workers}; "
        f"{run.skipped} were finished before, {run.redone} interrupted ones redone"
        + (f", {run.given_up} given up" if run.given_up else ""),
    ]
    if run.interrupted:
        lines.append("  interrupted: re-run the same command to resume")
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``pursuit-sweep``; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.timeout is not None and not args.timeout > 0:
        return _fail(f"--timeout: expected a number of seconds > 0, got {args.timeout:g}")
    if args.workers is not None and args.scheduler:
        return _fail(
            "--workers is for the local pool; with --scheduler the cluster's workers run the points"
        )
    if args.scheduler and not re.fullmatch(r"[a-z+]+://\S+", args.scheduler):
        return _fail(
            f"--scheduler: expected an address such as tcp://HOST:PORT, got {args.scheduler!r}"
        )
    try:
        sweep = load_sweep(args.sweep)
    except ScenarioError as exc:
        return _fail(str(exc))
    if args.plot_by is not None and args.plot_by not in sweep.keys:
        return _fail(
            f"--plot-by: {args.plot_by!r} is not a key of the sweep (keys: {', '.join(sweep.keys)})"
        )
    bar = _Bar(sweep.name, not args.quiet)
    try:
        run = run_sweep(
            sweep,
            args.store,
            workers=args.workers,
            scheduler=args.scheduler,
            retry_failed=args.retry_failed,
            timeout=args.timeout,
            progress=bar,
        )
    except (ScenarioError, StoreError, ClusterError) as exc:
        return _fail(str(exc))
    finally:
        bar.close()
    try:
        rows = sweep_rows(sweep, args.store)
    except StoreError as exc:  # e.g. the store was removed during the run
        return _fail(str(exc))
    print(_summary(sweep, run, rows))
    try:
        if args.csv:
            write_csv(sweep, args.store, args.csv)
        if args.plot:
            plot = Path(args.plot)
            plot_sweep_guideline(rows, sweep.keys, plot, by=args.plot_by, title=sweep.name)
            plot_pareto(
                rows,
                sweep.keys,
                plot.with_name(f"{plot.stem}-pareto{plot.suffix}"),
                title=sweep.name,
            )
        if args.html:
            Path(args.html).write_text(
                sweep_page(rows, sweep.keys, title=sweep.name), encoding="utf-8"
            )
    except StoreError as exc:
        return _fail(str(exc))
    except OSError as exc:
        return _fail(f"cannot write output: {exc}")
    if run.interrupted:
        return EXIT_INTERRUPTED
    return 0 if run.done == run.total else 1


def entry_point() -> None:
    """Console-script entry: ``sys.exit(main())``."""
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
