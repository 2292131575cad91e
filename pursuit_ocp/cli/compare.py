"""``pursuit-compare``: the log-barrier planner against the benchmarks of Sec. 5.3, closed loop.

See :mod:`pursuit_ocp.compare` for what is flown. Exit codes as ``pursuit-solve``,
from the worst outcome over the methods: 0 all ``ok``, 1 some
``margin_violated``/``missed``, 3 some ``solver_failed``, 2 bad input (one line
on stderr).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Optional, Sequence

from ..compare import compare
from ..errors import ScenarioError
from ..evaluation.results import write_result_json
from ..planning.baselines import METHODS
from ..plotting import plot_comparison
from ..scenario.loader import load_scenario
from ..viewer import compare_page
from .common import OneLineParser, fail

__all__ = ["main", "entry_point"]


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="pursuit-compare",
        description=(
            "Fly the log-barrier planner and the benchmark methods of Sec. 5.3 closed loop on one "
            "scenario (same robot, seed and intent predictions) and compare their metrics."
        ),
    )
    p.add_argument("scenario", help="scenario YAML file (see SCENARIO-SPEC)")
    p.add_argument(
        "--methods",
        default=",".join(METHODS),
        help=f"comma-separated subset of {','.join(METHODS)} (default: all)",
    )
    p.add_argument("--seed", type=int, help="override robot.seed")
    p.add_argument("--json", metavar="OUT.json", help="write {'methods': {...}} here")
    p.add_argument("--plot", metavar="OUT.png", help="draw the executed trajectories here")
    p.add_argument(
        "--html",
        metavar="OUT.html",
        help="write a self-contained interactive page here: one trace per method, "
        "toggled from the legend (see docs/viewer.md)",
    )
    p.add_argument(
        "--compact",
        action="store_true",
        help="leave each replan's plan and predictions out of the --json file",
    )
    return p


def _fail(message: str) -> int:
    return fail("pursuit-compare", message)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``pursuit-compare``; returns the exit code."""
    args = _parser().parse_args(argv)
    methods = list(dict.fromkeys(m.strip() for m in args.methods.split(",") if m.strip()))
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        return _fail(
            f"--methods: unknown method {unknown[0]!r}; expected a comma-separated "
            f"subset of {','.join(METHODS)}"
            if unknown
            else "--methods: empty list"
        )
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        return _fail(str(exc))
    if scenario.robot.kind != "unicycle":
        return _fail(
            f"{args.scenario}: robot.kind: {scenario.robot.kind!r} is not supported "
            "by pursuit-compare; use 'unicycle' (the simulated robot)"
        )
    if args.seed is not None:
        scenario = dataclasses.replace(
            scenario, robot=dataclasses.replace(scenario.robot, seed=args.seed)
        )
    result = compare(scenario, methods)
    print(
        f"{scenario.name}: closed loop, shrinking horizon, robot seed "
        f"{result.scenario.robot.seed}"
        + ("" if scenario.closed_loop else " (open-loop scenario flown closed loop)")
    )
    print(result.table())
    try:
        if args.json:
            write_result_json(result.to_dict(compact=args.compact), args.json)
        if args.html:
            Path(args.html).write_text(
                compare_page(result.scenario, result.to_dict()), encoding="utf-8"
            )
        if args.plot:
            runs = result.runs.items()
            plot_comparison(
                result.scenario,
                {k: r.mission.executed for k, r in runs},
                args.plot,
                metrics={k: r.mission.metrics for k, r in runs},
            )
    except OSError as exc:
        return _fail(f"cannot write output: {exc}")
    return result.outcome_code


def entry_point() -> None:
    """Console-script entry: ``sys.exit(main())``."""
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
