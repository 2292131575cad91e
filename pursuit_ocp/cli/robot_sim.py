"""``pursuit-robot-sim``: the simulated robot as a UDP server (the robot end of the bridge).

``pursuit-robot-sim [--listen HOST:PORT] --key-file FILE [--log OUT.json]
[--scenario SCENARIO.yaml | --start X Y HEADING_DEG]`` serves until SIGINT or
SIGTERM, then writes the log (what the robot really did: ``t_wall`` (Unix s),
``t_mission``, ``x``, ``y``, ``theta``, ``v``, ``mode`` arrays, reject
counters, events) and exits 0. ``pursuit-robot-sim --ros [--namespace NS]
--scenario SCENARIO.yaml [--log OUT.json]`` is the same robot as a ROS 2 node
(:mod:`pursuit_ocp.ros.sim_node`); its log adds ``cmd_t_wall``. Bad input or
usage: one line on stderr, exit 2.
Like :mod:`pursuit_ocp.cli.solve`, this module is the only place of its command
that prints.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
from typing import Optional, Sequence

from ..bridge.keys import load_key
from ..bridge.server import RobotServer
from ..errors import KeyFileError, ScenarioError
from ..ros.names import check_namespace
from ..scenario.config import RobotConfig
from ..scenario.loader import load_scenario
from .common import OneLineParser, fail

DEFAULT_LISTEN = "127.0.0.1:47800"


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="pursuit-robot-sim",
        description=(
            "Run the simulated unicycle in real time as a robot server for "
            "`pursuit-solve SCENARIO.yaml --robot udp://HOST:PORT --key-file FILE`."
        ),
    )
    p.add_argument(
        "--listen",
        metavar="HOST:PORT",
        default=DEFAULT_LISTEN,
        help=f"UDP address to serve on (default {DEFAULT_LISTEN}; port 0 picks one)",
    )
    p.add_argument(
        "--key-file", metavar="FILE", help="the 32-byte pre-shared key (required unless --ros)"
    )
    p.add_argument(
        "--ros",
        action="store_true",
        help="be a ROS 2 node instead (odom, cmd_vel, camera topics; needs the "
        "ros extra and --scenario); no key, no --listen",
    )
    p.add_argument(
        "--namespace",
        metavar="NS",
        default="/pursuit",
        help="with --ros: the topic namespace (default /pursuit)",
    )
    p.add_argument("--log", metavar="OUT.json", help="write what the robot did here on exit")
    p.add_argument(
        "--scenario",
        metavar="SCENARIO.yaml",
        help="take the start pose and the robot section (limits, PID, watchdog) from this scenario",
    )
    p.add_argument(
        "--start",
        nargs=3,
        type=float,
        metavar=("X", "Y", "HEADING_DEG"),
        help="start pose (default 0 0 0, or the scenario's)",
    )
    return p


def _fail(message: str) -> int:
    return fail("pursuit-robot-sim", message)


def _listen(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) < 65536:
        raise ValueError(f"--listen: expected HOST:PORT, got {text!r}")
    return host or "127.0.0.1", int(port)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run ``pursuit-robot-sim``; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.ros:
        return _main_ros(args)
    try:
        host, port = _listen(args.listen)
        key = load_key(args.key_file)
    except (ValueError, KeyFileError) as exc:
        return _fail(str(exc))
    config, heading = RobotConfig(), 0.0
    start: tuple[float, ...] = (0.0, 0.0)
    if args.scenario:
        try:
            sc = load_scenario(args.scenario)
        except ScenarioError as exc:
            return _fail(str(exc))
        config, start, heading = sc.robot, tuple(sc.pursuer.start), sc.pursuer.heading
    if args.start:
        if not all(map(math.isfinite, args.start)):
            return _fail("--start: expected finite numbers")
        start, heading = tuple(args.start[:2]), math.radians(args.start[2])
    server = RobotServer(key, config=config, start=start, heading=heading)
    try:
        bound = server.bind(host, port)
    except OSError as exc:
        return _fail(f"cannot listen on {host}:{port}: {exc.strerror or exc}")
    stopping = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stopping.append(True))
    print(f"pursuit-robot-sim: listening on udp://{bound[0]}:{bound[1]}", flush=True)
    try:
        server.serve(lambda: bool(stopping))
    finally:
        server.close()
    log = server.log()
    rejects = ", ".join(f"{k} {v}" for k, v in log.rejects.items() if v) or "none"
    print(
        f"pursuit-robot-sim: stopped after {len(log.t_wall)} ticks; rejected datagrams: {rejects}",
        flush=True,
    )
    return _write_log(args.log, log.to_dict())


def _write_log(path: Optional[str], log: dict) -> int:
    if path:
        try:
            with open(path, "w", encoding="utf-8") as fh:
                json.dump(log, fh)
        except OSError as exc:
            return _fail(f"cannot write the log: {exc}")
    return 0


def _main_ros(args) -> int:
    """``--ros``: the simulated robot as a ROS 2 node, until SIGINT or SIGTERM."""
    if not args.scenario:
        return _fail("--ros needs --scenario SCENARIO.yaml (the world it simulates)")
    if args.start:
        return _fail("--ros takes the start pose from --scenario; drop --start")
    try:
        namespace = check_namespace(args.namespace)
        sc = load_scenario(args.scenario)
    except (ValueError, ScenarioError) as exc:
        return _fail(str(exc))
    try:
        from ..ros.sim_node import RosRobotSim
    except ImportError as exc:
        return _fail(f"--ros needs the ros extra (pip install 'pursuit-ocp[ros]'): {exc}")
    stopping = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stopping.append(True))
    try:
        sim = RosRobotSim(sc, namespace)
    except ScenarioError as exc:
        return _fail(str(exc))
    print(
        f"pursuit-robot-sim: ROS 2 robot on {namespace} (ROS_DOMAIN_ID "
        f"{os.environ.get('ROS_DOMAIN_ID', '0')}), holding the world still until the "
        "first cmd_vel",
        flush=True,
    )
    try:
        sim.spin(lambda: bool(stopping))
    finally:
        sim.close()
    log = sim.log.to_dict()
    print(
        f"pursuit-robot-sim: stopped after {len(log['t_wall'])} ticks, "
        f"{len(log['cmd_t_wall'])} cmd_vel received, {log['dropped_cmd']} dropped",
        flush=True,
    )
    return _write_log(args.log, log)


def entry_point() -> None:
    """Console-script entry: ``sys.exit(main())``."""
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
