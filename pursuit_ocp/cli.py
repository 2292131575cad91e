"""``pursuit-solve``: plan a scenario, print a summary, write JSON and a plot.

The only module that prints and sets exit codes (contract section 3):
0 ok, 1 margin violated or missed, 2 bad input or usage, 3 solver failed.
"""
from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from .loader import ScenarioError, load_scenario
from .metrics import compute_metrics
from .planner import plan
from .results import EXIT_CODES, outcome_of, result_to_dict, write_result_json

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line and exit 2, like every other bad input."""

    def error(self, message):  # noqa: D401 - argparse's hook
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pursuit-solve", description=(
        "Plan an intent-aware interception with the log-barrier optimal control "
        "problem and report its metrics."))
    p.add_argument("scenario", help="scenario YAML file (see SCENARIO-SPEC)")
    p.add_argument("--json", metavar="OUT.json", help="write the result JSON here")
    p.add_argument("--plot", metavar="OUT.png", help="draw the plan here")
    p.add_argument("--method", choices=("direct", "indirect", "both"),
                   help="direct NLP, indirect PMP boundary-value problem, or both "
                        "(direct plan cross-checked by the indirect one); default: "
                        "the scenario's solver.method")
    p.add_argument("--nodes", type=int, metavar="N", help="override solver.nodes")
    return p


def _fail(message: str) -> int:
    print(f"pursuit-solve: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _summary(scenario, plan_result, metrics, outcome, cross) -> str:
    st = plan_result.stats
    lines = [f"{scenario.name}: {outcome}",
             f"  solver  {plan_result.method}/{st.name} {st.status}: {plan_result.message}; "
             f"{st.iterations} iterations, solve {st.solve_time_s * 1e3:.1f} ms, "
             f"build {st.build_time_s * 1e3:.1f} ms"]
    if plan_result.trajectory is not None:
        lines.append(f"  cost    J = {plan_result.cost:.6g}")
    if metrics is not None:
        msm = ", ".join(f"{k} {v:.3f} m" for k, v in metrics.msm.items()) or "no obstacles"
        lines.append(f"  metrics RMSTE {metrics.rmste:.3f} m, CE {metrics.ce:.3f} m^2/s, "
                     f"PV {metrics.pv:.3f} m/s, final miss {metrics.final_miss:.2e} m")
        lines.append(f"  margins {msm}" + (f"; VIOLATED: {', '.join(metrics.margin_violations)}"
                                           if metrics.margin_violations else ""))
    if cross is not None:
        lines.append(f"  indirect {cross['indirect_status']}: max |dp| "
                     f"{cross['max_position_diff']:.2e} m, cost rel diff "
                     f"{cross['cost_rel_diff']:.2e}")
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``pursuit-solve``; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.nodes is not None and args.nodes < 4:
        return _fail(f"--nodes: expected an integer >= 4, got {args.nodes}")
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        return _fail(str(exc))
    method = args.method or scenario.solver.method
    result = plan(scenario, method="indirect" if method == "indirect" else "direct",
                  nodes=args.nodes)
    cross = None
    if method == "both" and result.trajectory is not None:
        from .indirect import cross_check, solve_indirect
        from .problem import problem_from_scenario

        cross = cross_check(result, solve_indirect(problem_from_scenario(scenario), seed=result))
    metrics = compute_metrics(result.trajectory, scenario) if result.trajectory is not None else None
    outcome = outcome_of(result, metrics)
    print(_summary(scenario, result, metrics, outcome, cross))
    try:
        if args.json:
            write_result_json(result_to_dict(scenario, result, metrics, cross_check=cross),
                              args.json)
        if args.plot and result.trajectory is not None:
            from .plotting import plot_plan

            plot_plan(scenario, result.trajectory, metrics, args.plot,
                      title=f"{scenario.name}: {outcome}")
    except OSError as exc:
        return _fail(f"cannot write output: {exc}")
    return EXIT_CODES[outcome]


def entry_point() -> None:
    """Console-script entry: ``sys.exit(main())``."""
    sys.exit(main())
