"""Can a mission's start be kept out of every margin at all, by this robot?

A screen of the hard missions (:func:`~pursuit_ocp.testing.screen_failure`) and the
evidence of ``benchmarks/forced_start.py``: from the mission's start (at rest, its
heading) the robot flies every two-phase manoeuvre of a grid against the obstacles'
*true* laws, and the best least clearance to the nominal margins says whether some
manoeuvre keeps them. The open-loop plan may turn in place at once; the robot turns
at ``robot.max_turn_rate`` and gains speed at ``robot.max_acceleration``, so a start
that faces away from an obstacle closing on it can be lost whatever a planner knew.
The grid is finite: a negative clearance is evidence, not a proof.
"""

from __future__ import annotations

from itertools import product

import numpy as np

from ..mission.safety import unicycle_rollout
from ..scenario.config import Scenario

__all__ = ["ESCAPE_HORIZON", "ESCAPE_TURNS", "ESCAPE_SWITCHES", "start_escape"]

#: Seconds of flight each manoeuvre is judged over.
ESCAPE_HORIZON = 1.0
#: Turn rates of each phase: this many, evenly from -max to +max.
ESCAPE_TURNS = 11
#: When the first phase ends, s.
ESCAPE_SWITCHES = tuple(float(t) for t in np.arange(0.0, 0.6, 0.04))


def start_escape(
    scenario: Scenario, horizon: float = ESCAPE_HORIZON
) -> tuple[float, tuple[float, float, float, bool]]:
    """The best least clearance (m) of the robot's escapes from the start, and its manoeuvre.

    Each manoeuvre holds a turn rate ``w1`` until ``t1`` (standing, or at full speed),
    then drives at full speed turning at ``w2``: :data:`ESCAPE_TURNS` rates per phase,
    ``t1`` in :data:`ESCAPE_SWITCHES`, both ways of the first phase. The robot's speed
    command saturates at ``robot.max_speed`` and its speed changes at most
    ``robot.max_acceleration``: steps of ``robot.sim_step`` as the simulated robot flies
    (:func:`~pursuit_ocp.mission.safety.unicycle_rollout`).

    Parameters
    ----------
    scenario : Scenario
    horizon : float
        Seconds of flight judged (the clearance over ``(0, horizon]``).

    Returns
    -------
    (float, (float, float, float, bool))
        The best manoeuvre's least distance to any obstacle minus its nominal margin, m
        (< 0: every manoeuvre of the grid enters a margin), and that manoeuvre:
        ``w1`` (rad/s), ``t1`` (s), ``w2`` (rad/s), ``standing``.
    """
    cfg = scenario.robot
    turns = np.linspace(-cfg.max_turn_rate, cfg.max_turn_rate, ESCAPE_TURNS)
    grid = np.array(list(product(turns, ESCAPE_SWITCHES, turns, (1.0, 0.0))))
    w1, t1, w2, standing = (column[:, None] for column in grid.T)  # (M, 1) each
    dt = cfg.sim_step
    times = dt * np.arange(1, int(round(horizon / dt)) + 1)  # (J,): after each step
    first = times - dt < t1  # (M, J): the step starts in the first phase
    v_cmd = np.where(first & (standing > 0), 0.0, cfg.max_speed)
    w_cmd = np.where(first, w1, w2)
    start = (*scenario.pursuer.start, scenario.pursuer.heading, 0.0)
    path = unicycle_rollout(start, v_cmd, w_cmd, dt, cfg.max_acceleration)  # (M, J, 2)
    least = np.full(len(grid), np.inf)
    for o in scenario.obstacles:
        gap = np.hypot(*np.moveaxis(path - o.motion.position(times)[None], -1, 0)) - o.margin
        least = np.minimum(least, gap.min(axis=1))
    best = int(np.argmax(least))
    w1, t1, w2, standing = grid[best]
    return float(least[best]), (float(w1), float(t1), float(w2), bool(standing))
