"""How well a closed-loop run followed its plans (closed-loop ``metrics``, contract section 3).

:func:`tracking_metrics` gives ``tracking_deviation_rms`` and ``tracking_deviation_max``,
how far the executed (true) path strays from the plan in force at each executed sample
(the adopted plan most recently adopted at or before that time), and
``turn_saturation_share``, the share of time the applied turn-rate command is at the
robot's limit. A plan the robot cannot fly shows in both: the tracker saturates and the
path strays.

Units are SI throughout: metres, seconds, rad/s.
"""

from __future__ import annotations

from typing import Sequence, TypedDict

import numpy as np

from ..model.solution import FloatArray, PlanResult, Trajectory

__all__ = [
    "TrackingMetrics",
    "tracking_metrics",
    "tracking_deviation",
    "turn_saturation_share",
    "SATURATED",
]

#: A turn-rate command within this fraction of the limit counts as saturated.
SATURATED = 1e-9


class TrackingMetrics(TypedDict):
    """The closed-loop metrics of :func:`tracking_metrics` (fields of
    :class:`~pursuit_ocp.evaluation.metrics.Metrics`)."""

    tracking_deviation_rms: float
    tracking_deviation_max: float
    turn_saturation_share: float


def tracking_deviation(executed: Trajectory, plans: Sequence[PlanResult]) -> FloatArray:
    """Distance of each executed sample from the plan in force then, m.

    Parameters
    ----------
    executed : Trajectory
        The true robot samples, times t (n,) s.
    plans : sequence of PlanResult
        The adopted plans, in the order adopted; each trajectory's time grid starts
        at its replan time (plans without a trajectory are skipped).

    Returns
    -------
    ndarray, shape (k,)
        One distance per sample at or after the first plan's start, m (k <= n).
    """
    trajs = [p.trajectory for p in plans if p.trajectory is not None]
    if not trajs:
        return np.zeros(0)
    starts = np.array([tr.t[0] for tr in trajs])
    t = np.asarray(executed.t, dtype=float)
    which = np.searchsorted(starts, t + 1e-9, side="right") - 1  # the latest start <= t
    out = np.full(t.size, np.nan)
    for i in np.unique(which[which >= 0]):
        at = which == i
        s = trajs[i].sample(t[at])
        out[at] = np.hypot(executed.x[at] - s["x"], executed.y[at] - s["y"])
    return out[which >= 0]


def turn_saturation_share(commands: FloatArray, max_turn_rate: float, t_end: float) -> float:
    """The share of time the applied turn-rate command is at the limit.

    Parameters
    ----------
    commands : ndarray, shape (n, 3)
        ``(t, v, omega)`` of each applied command, held until the next one (the last
        until ``t_end``); s, m/s, rad/s.
    max_turn_rate : float
        The robot's limit, rad/s.
    t_end : float
        When the last command ended, s.

    Returns
    -------
    float
        In [0, 1]: the time with ``|omega| >= (1 - SATURATED) max_turn_rate`` over the
        total; 0 without commands.
    """
    commands = np.asarray(commands, dtype=float).reshape(-1, 3)
    if commands.shape[0] == 0:
        return 0.0
    held = np.diff(np.append(commands[:, 0], max(t_end, commands[-1, 0])))
    total = float(held.sum())
    if total <= 0:
        return 0.0
    saturated = np.abs(commands[:, 2]) >= (1 - SATURATED) * max_turn_rate
    return float(held[saturated].sum() / total)


def tracking_metrics(
    executed: Trajectory,
    plans: Sequence[PlanResult],
    commands: FloatArray,
    max_turn_rate: float,
) -> TrackingMetrics:
    """The closed-loop tracking metrics of one run.

    Parameters
    ----------
    executed, plans
        As for :func:`tracking_deviation`.
    commands, max_turn_rate
        As for :func:`turn_saturation_share` (the last command ends at ``executed``'s end).

    Returns
    -------
    TrackingMetrics
        ``tracking_deviation_rms`` and ``tracking_deviation_max`` (m; NaN without a
        plan) and ``turn_saturation_share`` (in [0, 1]), floats.
    """
    dev = tracking_deviation(executed, plans)
    return {
        "tracking_deviation_rms": float(np.sqrt(np.mean(dev**2))) if dev.size else float("nan"),
        "tracking_deviation_max": float(dev.max()) if dev.size else float("nan"),
        "turn_saturation_share": turn_saturation_share(
            commands, max_turn_rate, float(executed.t[-1])
        ),
    }
