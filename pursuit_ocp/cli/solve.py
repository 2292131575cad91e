"""``pursuit-solve``: plan a scenario, print a summary, write JSON and a plot.

The only module that prints and sets exit codes (contract section 3):
0 ok, 1 margin violated or missed, 2 bad input or usage, 3 solver failed.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..app import ScenarioRun, run_scenario
from ..bridge.client import fly_mission, parse_robot_url
from ..bridge.keys import load_key
from ..camera.source import MarkerPosedRobot
from ..errors import KeyFileError, LinkError, ScenarioError
from ..evaluation.results import EXIT_CODES, replan_time_metrics, write_result_json
from ..mission.plant import SimulatedUnicycle
from ..planning.budget import clock_of
from ..plotting import animate_mission, plot_mission, plot_plan
from ..ros.names import parse_ros_robot
from ..scenario.examples import example_names
from ..scenario.loader import load_scenario
from ..scenario.radii import scenario_warnings, strict_check
from ..scenario.schema import scenario_schema
from ..viewer import mission_page
from .camera import camera_source
from .common import fail
from .solve_parser import solve_parser


def _fail(message: str) -> int:
    return fail("pursuit-solve", message)


def _summary(scenario, plan_result, metrics, outcome, cross) -> str:
    st = plan_result.stats
    lines = [
        f"{scenario.name}: {outcome}",
        f"  solver  {plan_result.method}/{st.name} {st.status}: {plan_result.message}; "
        f"{st.iterations} iterations, solve {st.solve_time_s * 1e3:.1f} ms, "
        f"build {st.build_time_s * 1e3:.1f} ms",
    ]
    if plan_result.trajectory is not None:
        lines.append(f"  cost    J = {plan_result.cost:.6g}")
    if metrics is not None:
        msm = ", ".join(f"{k} {v:.3f} m" for k, v in metrics.msm.items()) or "no obstacles"
        lines.append(
            f"  metrics RMSTE {metrics.rmste:.3f} m, CE {metrics.ce:.3f} m^2/s, "
            f"PV {metrics.pv:.3f} m/s, final miss {metrics.final_miss:.2e} m"
        )
        lines.append(
            f"  margins {msm}"
            + (
                f"; VIOLATED: {', '.join(metrics.margin_violations)}"
                if metrics.margin_violations
                else ""
            )
        )
    lines += _extra_lines(scenario, metrics)
    if cross is not None:
        lines.append(
            f"  indirect {cross['indirect_status']} "
            f"(vs direct at N = {cross.get('direct_nodes')}): max |dp| "
            f"{cross['max_position_diff']:.2e} m, cost rel diff "
            f"{cross['cost_rel_diff']:.2e}"
        )
    return "\n".join(lines)


def _extra_lines(scenario, metrics) -> list[str]:
    """The true-shape clearances and the scenario's warnings, one line each."""
    lines = []
    if metrics is not None and metrics.shape_clearance:
        lines.append(
            "  clearance "
            + ", ".join(f"{k} {v:.3f} m" for k, v in metrics.shape_clearance.items())
            + " (pursuer body to the true shape)"
        )
    lines += [f"  warning {w.key}: {w.message}" for w in scenario_warnings(scenario)]
    return lines


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``pursuit-solve``; returns the exit code."""
    parser = solve_parser()
    args = parser.parse_args(argv)
    if args.schema:
        print(json.dumps(scenario_schema(), indent=2))
        return 0
    if args.list_examples:
        print("\n".join(example_names("scenarios")))
        return 0
    if args.scenario is None:  # optional only for --schema; the message argparse gave before
        parser.error("the following arguments are required: scenario")
    if args.nodes is not None and args.nodes < 4:
        return _fail(f"--nodes: expected an integer >= 4, got {args.nodes}")
    try:
        scenario = load_scenario(args.scenario)
        if args.strict:
            strict_check(scenario)
    except ScenarioError as exc:
        return _fail(str(exc))
    for flag, given in (
        ("--robot", args.robot),
        ("--frames", args.frames),
        ("--camera", args.camera),
    ):
        if given is not None and not scenario.closed_loop:
            return _fail(
                f"{args.scenario}: {flag} flies the closed loop; the scenario needs "
                "controller: {mode: shrinking}"
            )
    if args.frames is not None and args.camera is not None:
        return _fail("--frames and --camera: give one measurement source, not both")
    if args.fps is not None and args.frames is None:
        return _fail("--fps: only with --frames VIDEO")
    if scenario.closed_loop:
        return _closed_loop(args, scenario)
    run = run_scenario(scenario, method=args.method, nodes=args.nodes)
    result, metrics, outcome = run.plan, run.metrics, run.outcome
    assert result is not None  # an open-loop run always has its plan
    print(_summary(scenario, result, metrics, outcome, run.cross_check))
    try:
        if args.json:
            write_result_json(run.to_dict(), args.json)
        if args.html:
            _write_html(scenario, run.to_dict(), args.html)
        if args.plot and result.trajectory is not None:
            plot_plan(
                scenario, result.trajectory, metrics, args.plot, title=f"{scenario.name}: {outcome}"
            )
    except OSError as exc:
        return _fail(f"cannot write output: {exc}")
    return EXIT_CODES[outcome]


def _mission_summary(scenario, mission, verbose: bool) -> str:
    m, rp = mission.metrics, mission.replans
    times = [r["solve_time_s"] for r in rp]
    lines = [
        f"{scenario.name}: {mission.outcome} (closed loop, shrinking horizon, direct method)",
        f"  mission {len(rp)} replans, {sum(r['fallback'] for r in rp)} fallbacks; solve "
        f"time total {sum(times):.2f} s, max {max(times, default=0.0) * 1e3:.0f} ms; "
        f"ended at t = {mission.executed.t[-1]:.2f} s",
    ]
    msm = ", ".join(f"{k} {v:.3f} m" for k, v in m.msm.items()) or "no obstacles"
    lines.append(
        f"  metrics RMSTE {m.rmste:.3f} m, CE {m.ce:.3f} m^2/s, PV {m.pv:.3f} m/s, "
        f"final miss {m.final_miss:.3f} m (executed, against the ground truth)"
    )
    lines.append(
        f"  margins {msm}"
        + (f"; VIOLATED: {', '.join(m.margin_violations)}" if m.margin_violations else "")
    )
    lines += _extra_lines(scenario, m)
    lines.append(_replan_time_line(scenario, rp))
    events = [str(e) for e in mission.log if verbose or e.kind not in ("replan", "rules")]
    lines += [f"  | {e}" for e in events]
    return "\n".join(lines)


def _replan_time_line(scenario, replans) -> str:
    """Replan times after the first plan (p50, p99, max; ms) against the budget."""
    rt = replan_time_metrics(replans)
    ctl = scenario.controller
    budget = (
        f"budget {ctl.replan_budget * 1e3:.3g} ms ({clock_of(scenario)} clock)"
        if ctl.replan_budget is not None
        else "no budget"
    )
    deadlines = sum(bool(r.get("deadline")) for r in replans)
    if rt["replan_time_max"] is None:
        return f"  replan time: no replan after the first plan; {budget}"
    p50, p99, top = (1e3 * float(rt[f"replan_time_{k}"] or 0.0) for k in ("p50", "p99", "max"))
    return (
        f"  replan time p50 {p50:.1f} ms, p99 {p99:.1f} ms, max {top:.1f} ms "
        f"(after the first plan, build excluded); {budget}, {deadlines} over it"
    )


def _closed_loop(args, scenario) -> int:
    """Fly the mission (contract: ``executed`` + ``replans``, metrics on executed)."""
    ros = (args.robot or "").startswith("ros") or (not args.robot and scenario.robot.kind == "ros")
    if ros and (args.frames is not None or args.camera is not None):
        return _fail(
            "--frames/--camera go with the simulated robot or --robot udp://; "
            "over ROS the target and obstacles come from its topics"
        )
    source = wrap = None
    if args.frames is not None or args.camera is not None:
        source, problem = camera_source(scenario, args.frames, args.fps, args.camera)
        if problem:
            return _fail(problem)
        if args.camera is not None and scenario.camera.markers.pursuer is not None:

            def wrap(robot):
                return MarkerPosedRobot(robot, source)

    if args.robot or scenario.robot.kind in ("udp", "ros"):
        mission = _fly_ros(args, scenario) if ros else _fly(args, scenario, source, wrap)
        if isinstance(mission, int):
            return mission
        run = ScenarioRun.from_mission(scenario, mission, source)
    else:
        robot = None
        if wrap is not None:
            robot = wrap(SimulatedUnicycle.from_scenario(scenario))
        run = run_scenario(scenario, nodes=args.nodes, robot=robot, source=source)
        mission = run.mission
    print(_mission_summary(scenario, mission, args.verbose))
    if source is not None:
        print(_camera_summary(source, mission, args))
    try:
        if args.json:
            write_result_json(run.to_dict(compact=args.compact), args.json)
        if args.html:
            _write_html(scenario, run.to_dict(), args.html)
        if args.plot:
            plot_mission(scenario, mission, args.plot)
        if args.animate:
            animate_mission(scenario, mission, args.animate)
    except OSError as exc:
        return _fail(f"cannot write output: {exc}")
    return EXIT_CODES[mission.outcome]


def _write_html(scenario, result: dict, path) -> None:
    """``--html``: the viewer page of the run (always with the replan details)."""
    Path(path).write_text(mission_page(scenario, result), encoding="utf-8")


def _pct(x: float) -> str:
    return f"{100 * x:3.0f}%" if x == x else "  ?%"


def _camera_summary(source, mission, args) -> str:
    """The camera lines of the summary: counts, residual, the pursuer marker vs the pursuer."""
    c = source.summary()
    where = args.frames if args.frames is not None else f"camera {args.camera}"
    lines = [
        f"  camera  {c['frames']} frames from {where}: {c['detections']} detections, "
        f"residual RMS {c['residual_rms'] * 1e3:.1f} mm; {c['unreadable']} unreadable "
        f"(skipped), {c['duplicates_dropped']} duplicate-id markers dropped"
    ]
    seen = [r for r in source.records if r["kind"] == "pursuer"]
    if seen and args.frames is not None:
        ex = mission.executed
        t = [r["t"] for r in seen]
        d = np.hypot(
            np.array([r["x"] for r in seen]) - np.interp(t, ex.t, ex.x),
            np.array([r["y"] for r in seen]) - np.interp(t, ex.t, ex.y),
        )
        lines.append(
            f"  pursuer marker seen in {len(seen)} frames: RMS "
            f"{np.sqrt(np.mean(d**2)):.3f} m from the simulated pursuer"
        )
    lines += [f"  | {e}" for e in source.events]
    return "\n".join(lines)


def _fly(args, scenario, source=None, wrap=None):
    """``--robot``: fly against a robot server; the MissionResult, or an exit code."""
    if not args.robot:
        return _fail(
            f"{args.scenario}: robot.kind 'udp' needs --robot udp://HOST:PORT and --key-file FILE"
        )
    try:
        address, key = parse_robot_url(args.robot), load_key(args.key_file)
    except (ValueError, KeyFileError) as exc:
        return _fail(str(exc))

    def progress(s):
        late = f"  no feedback for {s.feedback_age:.1f} s" if s.feedback_age > 0.5 else ""
        print(
            f"  t={s.t:6.2f} s  distance {s.distance:5.2f} m  loss up {_pct(s.loss_up)} "
            f"down {_pct(s.loss_down)}  RTT {s.rtt * 1e3:5.1f} ms  robot "
            f"{s.robot_mode.lower()}{late}",
            flush=True,
        )

    try:
        flight = fly_mission(
            scenario, address, key, nodes=args.nodes, progress=progress, source=source, wrap=wrap
        )
    except LinkError as exc:
        return _fail(str(exc))
    ln = flight.link

    def rej(d):
        return ", ".join(f"{k} {v}" for k, v in d.items() if v) or "none"

    print(
        f"  link   {ln.sessions} session(s), loss up {_pct(ln.loss_up)} down "
        f"{_pct(ln.loss_down)}, RTT {ln.rtt * 1e3:.1f} ms; dropped here: {rej(ln.rejects)}; "
        f"by the robot: {rej(ln.robot_rejects)}"
    )
    for e in flight.events:
        print(f"  | {e}")
    return flight.mission


def _fly_ros(args, scenario):
    """``--robot ros[:/NS]``: fly as a ROS 2 node; the MissionResult, or an exit code."""
    if not args.robot:
        return _fail(
            f"{args.scenario}: robot.kind 'ros' needs --robot ros or --robot ros:/NAMESPACE"
        )
    try:
        namespace = parse_ros_robot(args.robot)
    except ValueError as exc:
        return _fail(str(exc))
    try:
        from ..ros.flight import fly_ros_mission
    except ImportError as exc:
        return _fail(f"--robot ros needs the ros extra (pip install 'pursuit-ocp[ros]'): {exc}")

    def progress(s):
        age = s["odom_age"]
        late = f"  no odom for {age:.1f} s" if age is not None and age > 0.5 else ""
        stale = f"  stale: {', '.join(s['stale'])}" if s["stale"] else ""
        print(
            f"  t={s['t']:6.2f} s  plans {s['replans']:3d}  cmd_vel {s['commands']:5d}"
            f"{late}{stale}",
            flush=True,
        )

    try:
        flight = fly_ros_mission(scenario, namespace, nodes=args.nodes, progress=progress)
    except (LinkError, ScenarioError) as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:
        print("pursuit-solve: interrupted; zero Twist sent", file=sys.stderr)
        return 130
    dropped = ", ".join(f"{k} {v}" for k, v in flight.dropped.items() if v) or "none"
    print(
        f"  ros    {namespace}: {flight.commands} cmd_vel at {flight.cmd_rate:.1f} Hz, "
        f"longest gap {flight.cmd_max_gap * 1e3:.0f} ms; non-finite messages dropped: "
        f"{dropped}"
    )
    return flight.mission


def entry_point() -> None:
    """Console-script entry: ``sys.exit(main())``."""
    sys.exit(main())
