"""The plans a replan weighs: the acceptance check, the warm start, the tracking reference
and the stand-in without a plan (pure functions of a plan and a problem).

* :func:`check_plan` -- why a plan must not be adopted for a problem.
* :func:`warm_guess` -- the plan in force on a new grid, shifted to the new ends.
* :func:`tracking_reference` -- the plan as the tracker follows it.
* :func:`hold_plan` -- stay where the robot is (before any plan exists).

Units: s, m, m/s.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..evaluation.metrics import dense_time_grid
from ..model.problem import ProblemData
from ..model.solution import PlanResult, SolverStats, Trajectory
from ..planning.initial import Guess, guess_from_path

__all__ = ["check_plan", "warm_guess", "tracking_reference", "hold_plan", "MARGIN_TOLERANCE"]

#: A replan may dip below a (predicted) margin between nodes by at most this, m.
MARGIN_TOLERANCE = 2e-3


def check_plan(result: PlanResult, data: ProblemData) -> Optional[str]:
    """Why a plan must not be adopted for ``data``, or None if it may.

    A plan is rejected when the solver failed, a value is not finite, a speed
    is outside ``[0, v_max)``, its ends miss the start or the predicted target
    end (1 mm, 1 us), or it enters a predicted margin by more than
    :data:`MARGIN_TOLERANCE` (checked 8 times per interval).
    """
    traj = result.trajectory
    if not result.success or traj is None:
        return f"solver failed ({result.status})"
    arrays = (traj.t, traj.x, traj.y, traj.v, traj.theta)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        return "non-finite values in the plan"
    if np.any(traj.v < -1e-6 * data.v_max) or np.any(traj.v >= data.v_max):
        return "plan speed outside [0, v_max)"
    ends = np.array([[traj.x[0], traj.y[0]], [traj.x[-1], traj.y[-1]]])
    if (
        np.max(np.hypot(*(ends - [data.start, data.target_end()]).T)) > 1e-3
        or abs(traj.t[0] - data.t0) > 1e-6
        or abs(traj.t[-1] - data.t_final) > 1e-6
    ):
        return "plan does not join the pose to the predicted target end"
    if data.n_obstacles:
        grid = dense_time_grid(traj.t, samples_per_interval=8)
        p = np.column_stack([np.interp(grid, traj.t, traj.x), np.interp(grid, traj.t, traj.y)])
        d = p - data.obstacle_positions(grid)  # (m, n, 2)
        gaps = np.min(np.hypot(d[..., 0], d[..., 1]), axis=1) - data.margins
        inside = np.flatnonzero(gaps < -MARGIN_TOLERANCE)
        if inside.size:
            i = int(inside[0])
            return f"plan enters the predicted margin of {data.names[i]!r} by {-gaps[i]:.3f} m"
    return None


def warm_guess(prev: Trajectory, data: ProblemData, nodes: int) -> Guess:
    """The previous plan on the new grid of ``nodes`` intervals, shifted to the new start
    and end (linearly blended along the horizon)."""
    t = np.linspace(data.t0, data.t_final, nodes + 1)
    s = prev.sample(t)
    X = np.vstack([s["x"], s["y"]])
    tau = (t - data.t0) / (data.t_final - data.t0)
    X = X + np.outer(data.start - X[:, 0], 1 - tau) + np.outer(data.target_end() - X[:, -1], tau)
    return guess_from_path(X, (data.t_final - data.t0) / nodes, "warm")


def tracking_reference(traj: Trajectory) -> Trajectory:
    """The plan as a tracking reference: where it stands still (v ~ 0) its heading is
    arbitrary, so the heading of the next moving interval is used (no pointless turns)."""
    moving = traj.v > 1e-3 * max(float(np.max(traj.v)), 1e-9)
    if moving.all() or not moving.any():
        return traj
    idx = np.where(moving, np.arange(traj.v.size), traj.v.size)
    nxt = np.minimum.accumulate(idx[::-1])[::-1]  # next moving index (or n)
    last = int(np.flatnonzero(moving)[-1])
    theta = traj.theta[np.where(nxt < traj.v.size, nxt, last)]
    return Trajectory(
        t=traj.t,
        x=traj.x,
        y=traj.y,
        v=traj.v,
        theta=theta,
        piecewise_constant_controls=traj.piecewise_constant_controls,
    )


def hold_plan(p: np.ndarray, t0: float, t1: float) -> PlanResult:
    """A stand-in when no plan exists yet: stay at ``p`` (m) from ``t0`` to ``t1`` (s);
    not a success."""
    traj = Trajectory(
        t=np.array([t0, t1]),
        x=np.full(2, p[0]),
        y=np.full(2, p[1]),
        v=np.zeros(2),
        theta=np.zeros(2),
        piecewise_constant_controls=True,
    )
    return PlanResult(
        False,
        "hold",
        "no plan yet: holding position",
        "none",
        traj,
        math.nan,
        SolverStats("none", "hold", 0, 0.0, 0.0, 0, 0),
    )
