"""Generators of scenarios and missions for tests and benchmarks.

* :mod:`.randomized` -- :func:`random_scenario` (open loop), :func:`random_mission`
  (closed loop) and :func:`exhaustive_guesses` (many random initial guesses).
* :mod:`.hard` -- :func:`hard_mission`, the hard closed-loop missions of the
  closed-loop safety benchmark (``benchmarks/closed_loop_safety.py``), with
  :func:`hard_mission_dict` (the plain data) and :func:`draw_hard_mission`
  (one draw, without the screen's solve).
* :mod:`.escape` -- :func:`start_escape`, whether the robot can keep out of every
  margin from a mission's start (a part of the hard missions' screen).

This module only re-exports.
"""

from .randomized import exhaustive_guesses, random_mission, random_scenario
from .escape import start_escape
from .hard import (
    MOTIONS,
    HardDraw,
    clearances,
    draw_hard_mission,
    hard_mission,
    hard_mission_dict,
    screen_failure,
)

__all__ = [
    "random_scenario",
    "random_mission",
    "exhaustive_guesses",
    "MOTIONS",
    "HardDraw",
    "draw_hard_mission",
    "hard_mission",
    "hard_mission_dict",
    "clearances",
    "screen_failure",
    "start_escape",
]
