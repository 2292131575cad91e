"""The command line of ``pursuit-solve``: its argument parser, built group by group.

:func:`solve_parser` adds, in order, the scenario and the flags that print and exit,
the output files, the solver overrides and the closed loop's flags
(:mod:`pursuit_ocp.cli.solve` runs what they ask for).
"""

from __future__ import annotations

import argparse

from ..planning.plan import METHODS
from ..version import __version__
from .common import OneLineParser

__all__ = ["solve_parser"]


def solve_parser() -> argparse.ArgumentParser:
    """The argument parser of ``pursuit-solve`` (its ``--help`` lists the flags in this order)."""
    p = OneLineParser(
        prog="pursuit-solve",
        description=(
            "Plan an intent-aware interception with the log-barrier optimal control "
            "problem and report its metrics."
        ),
    )
    _add_input_arguments(p)
    _add_output_arguments(p)
    _add_solver_arguments(p)
    _add_closed_loop_arguments(p)
    return p


def _add_input_arguments(p: argparse.ArgumentParser) -> None:
    """The scenario, and the flags that print something and exit."""
    p.add_argument(
        "scenario",
        nargs="?",
        help="scenario YAML file (see SCENARIO-SPEC), or example:NAME for a shipped "
        "one (--list-examples); required unless --schema or --list-examples",
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    p.add_argument(
        "--schema",
        action="store_true",
        help="print the JSON Schema (draft 2020-12) of scenario files and exit",
    )
    p.add_argument(
        "--list-examples",
        action="store_true",
        help="list the shipped example scenarios (names for example:NAME) and exit",
    )


def _add_output_arguments(p: argparse.ArgumentParser) -> None:
    """Where the result JSON, the plot and the interactive page go."""
    p.add_argument("--json", metavar="OUT.json", help="write the result JSON here")
    p.add_argument("--plot", metavar="OUT.png", help="draw the plan here")
    p.add_argument(
        "--html",
        metavar="OUT.html",
        help="write a self-contained interactive page of the run here (offline; "
        "closed loop: replays every replan; see docs/viewer.md)",
    )
    p.add_argument(
        "--compact",
        action="store_true",
        help="closed loop: leave each replan's plan and predictions out of the result JSON",
    )


def _add_solver_arguments(p: argparse.ArgumentParser) -> None:
    """Input strictness and the solver overrides."""
    p.add_argument(
        "--strict",
        action="store_true",
        help="make a scenario warning (a margin below r_obs + r_pursuer) bad input",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        help="direct NLP, indirect PMP boundary-value problem, or both "
        "(direct plan cross-checked by the indirect one); default: "
        "the scenario's solver.method",
    )
    p.add_argument("--nodes", type=int, metavar="N", help="override solver.nodes")


def _add_closed_loop_arguments(p: argparse.ArgumentParser) -> None:
    """The closed loop's replay, log, robot link and measurement sources."""
    p.add_argument(
        "--animate",
        metavar="OUT.gif",
        help="closed loop: write an animated replay of the mission here",
    )
    p.add_argument(
        "-v", "--verbose", action="store_true", help="closed loop: print the whole mission log"
    )
    p.add_argument(
        "--robot",
        metavar="udp://HOST:PORT | ros | ros:/NAMESPACE",
        help="closed loop: fly against the robot server there (pursuit-robot-sim), "
        "or as a ROS 2 node on the topics of /pursuit or NAMESPACE "
        "(pursuit-robot-sim --ros; needs the ros extra)",
    )
    p.add_argument(
        "--key-file", metavar="FILE", help="with --robot: the 32-byte pre-shared key of the link"
    )
    p.add_argument(
        "--frames",
        metavar="DIR|VIDEO",
        help="closed loop: replay a recorded experiment, the target and obstacles "
        "measured from ArUco markers in these frames (a folder of images named "
        "by their time in ms, or with a frames.csv of file,t, or a video "
        "file); needs the scenario's camera section and the camera extra",
    )
    p.add_argument(
        "--fps",
        type=float,
        metavar="F",
        help="with --frames VIDEO: frames per second (default: the file's rate)",
    )
    p.add_argument(
        "--camera",
        metavar="INDEX",
        help="closed loop: measure from a live camera device (cv2.VideoCapture "
        "INDEX; a video file is read the same way, one frame per "
        "sample_period); the pursuer's marker, if marked, gives its pose",
    )
