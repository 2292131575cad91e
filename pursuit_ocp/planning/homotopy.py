"""Homotopy classes of plans: on which side a plan passes each obstacle.

Each obstacle near the route can be passed on one side or the other
(:mod:`~pursuit_ocp.planning.initial` starts the search from both). For a moving
obstacle the side is a property of the *relative* path ``r(t) = p(t) - o(t)``
(plan minus the obstacle's predicted track): passing it one way makes ``r`` turn
counter-clockwise round the obstacle, the other way clockwise -- passing behind
a crossing obstacle and passing in front of it are two classes, as they should be.
At the closest approach ``r`` is perpendicular to the relative velocity
``w = dr/dt``, so the sign of the cross product ``r x w`` there names the side
robustly (it is large exactly where it is judged).

:func:`passing` classifies one plan against the predictions it was made with;
:func:`class_changes` says which obstacles two plans pass on different sides,
counting only those the earlier plan came near (:data:`NEAR_CLEARANCE`): an
obstacle the plan kept well away from is no decision, so passing it the other
way is no switch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..evaluation.metrics import dense_time_grid
from ..model.problem import ProblemData

__all__ = ["Passing", "passing", "class_changes", "NEAR_CLEARANCE"]

#: A plan "comes near" an obstacle when its least clearance (centre distance minus
#: the margin) is below this, m: about the reach of the steering barrier, since plans
#: at the default weights pass obstacles they swerve round some 0.5 m clear.
NEAR_CLEARANCE = 1.0


@dataclass(frozen=True)
class Passing:
    """How one plan passes the obstacles of its problem (:func:`passing`).

    Attributes
    ----------
    names : tuple of str
        The obstacles, in the problem's order.
    sides : ndarray of int, shape (m,)
        +1: the relative path turns counter-clockwise round the obstacle (the
        obstacle is on the plan's left, seen in the obstacle's frame); -1:
        clockwise (on its right); 0: the plan does not pass it -- the closest
        approach is the plan's start (it only moves away) or its end (it stops
        before passing, e.g. at a target next to the obstacle), or the plan runs
        through the centre.
    clearance : ndarray, shape (m,)
        Least distance to the obstacle's centre minus its margin, m.
    time : ndarray, shape (m,)
        When that closest approach happens, s.
    """

    names: tuple[str, ...]
    sides: np.ndarray
    clearance: np.ndarray
    time: np.ndarray

    def side_of(self, name: str) -> int:
        """The side (+1, -1, 0) of the obstacle ``name``; 0 if the plan does not know it."""
        if name not in self.names:
            return 0
        return int(self.sides[self.names.index(name)])

    def label(self) -> str:
        """The class as text: ``name:L`` / ``name:R`` per decided obstacle (L = +1)."""
        return " ".join(f"{n}:{'L' if s > 0 else 'R'}" for n, s in zip(self.names, self.sides) if s)


def passing(
    t: npt.ArrayLike,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    data: ProblemData,
    *,
    samples_per_interval: int = 8,
) -> Passing:
    """Classify a plan: the side it passes each obstacle on, judged against ``data``.

    Parameters
    ----------
    t, x, y : array_like, shape (n,)
        The plan's sample times (s, increasing) and positions (m); it is taken as
        linear between samples.
    data : ProblemData
        The problem the plan was made for: its obstacle tracks (the predictions,
        in closed loop), margins and names.
    samples_per_interval : int
        Dense samples per plan interval on which the closest approach is sought.

    Returns
    -------
    Passing
        See the class; ``sides[i]`` is ``sign(r x w)`` at the closest approach to
        obstacle ``i`` (``r`` relative position, ``w`` relative velocity).
    """
    t = np.asarray(t, dtype=float)
    grid = dense_time_grid(t, samples_per_interval=samples_per_interval)
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    p = np.column_stack([np.interp(grid, t, xs), np.interp(grid, t, ys)])
    m = data.n_obstacles
    sides, clearance, when = np.zeros(m, dtype=int), np.full(m, np.inf), np.full(m, np.nan)
    if m == 0 or grid.size < 2:
        return Passing(tuple(data.names), sides, clearance, when)
    r = p[None] - data.obstacle_positions(grid)  # (m, n, 2)
    w = np.gradient(r, grid, axis=1)
    dist = np.hypot(r[..., 0], r[..., 1])
    j = np.argmin(dist, axis=1)
    rows = np.arange(m)
    cross = r[rows, j, 0] * w[rows, j, 1] - r[rows, j, 1] * w[rows, j, 0]
    # A pass at speed s and distance d has |r x w| = d s; below a micrometre per
    # second there is no side to speak of.
    passes = (j > 0) & (j < grid.size - 1) & (np.abs(cross) > 1e-6)
    sides = np.where(passes, np.sign(cross), 0).astype(int)
    clearance = dist[rows, j] - np.asarray(data.margins, dtype=float)
    return Passing(tuple(data.names), sides, clearance, grid[j])


def class_changes(
    before: Passing, after: Passing, *, near: float = NEAR_CLEARANCE
) -> tuple[str, ...]:
    """The obstacles ``after`` passes on the other side from ``before``.

    Only obstacles ``before`` came near (clearance below ``near``, m) and both
    plans decide a side for (non-zero) count: the others are no switch.
    Obstacles are matched by name, so the two plans' problems may list different
    obstacles (an obstacle only one of them knows is no switch either).

    Returns
    -------
    tuple of str
        Their names, in ``before``'s order; empty when the class is kept.
    """
    changed = []
    for name, side, gap in zip(before.names, before.sides, before.clearance):
        now = after.side_of(name)
        if side and now and gap < near and now != side:
            changed.append(name)
    return tuple(changed)
