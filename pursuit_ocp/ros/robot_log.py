"""The simulated ROS robot's log, and a mission judged on it against the ground truth.

No rclpy here: tests and benchmarks read the log of ``pursuit-robot-sim --ros``
with :func:`judge_log`. Units: s, m, rad, m/s.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..evaluation.metrics import Metrics, compute_metrics
from ..model.solution import Trajectory
from ..scenario.config import Scenario

__all__ = ["RobotLogBook", "judge_log", "cmd_timing"]

_EPS = 1e-9


def _arr(values) -> list:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, float)]


class RobotLogBook:
    """Rows of what the robot did, one per tick, plus events and command arrivals.

    ``t_mission`` is -1 while the world is held still (before the first cmd_vel).
    """

    def __init__(self, max_rows: int = 1_000_000):
        self._rows: list = []
        self.events: list = []
        self.cmd_t_wall: list = []
        self.dropped = 0
        self._max = int(max_rows)

    def row(self, t_wall: float, t_mission: float, state, mode: int) -> None:
        """One tick: Unix time, mission time (s), true ``(x, y, theta, v)``, mode."""
        if len(self._rows) < self._max:
            self._rows.append((t_wall, t_mission, *map(float, state), int(mode)))

    def event(self, t_wall: float, t_mission: float, text: str) -> None:
        """Something happened (start, watchdog, resumption)."""
        self.events.append({"t_wall": t_wall, "t_mission": t_mission, "text": text})

    def to_dict(self) -> dict:
        """``t_wall, t_mission, x, y, theta, v, mode, events, cmd_t_wall, dropped_cmd``."""
        rows = np.array(self._rows, dtype=float).reshape(-1, 7)
        out = {
            k: _arr(rows[:, i])
            for i, k in enumerate(("t_wall", "t_mission", "x", "y", "theta", "v"))
        }
        return out | {
            "mode": [int(m) for m in rows[:, 6]],
            "events": list(self.events),
            "cmd_t_wall": _arr(self.cmd_t_wall),
            "dropped_cmd": self.dropped,
        }


def judge_log(scenario: Scenario, log: dict) -> tuple[Trajectory, Metrics, str]:
    """The mission the robot really flew, from its log, against the ground truth.

    The executed trajectory is the log from mission time 0 up to T_int, or to
    the first time within ``controller.intercept_window`` of T_int that the
    pursuer is inside the interception ball of the true target (the loop's rule).

    Parameters
    ----------
    scenario : Scenario
    log : dict
        As written by ``pursuit-robot-sim --ros --log``.

    Returns
    -------
    executed : Trajectory
    metrics : Metrics
    outcome : str
        ``margin_violated``, ``missed`` or ``ok`` (the plan is not known here).
    """
    tm = np.array([np.nan if v is None else v for v in log["t_mission"]], float)
    keep = np.flatnonzero(np.isfinite(tm) & (tm >= 0) & (tm <= scenario.mission.t_int + 0.02))
    keep = keep[np.unique(tm[keep], return_index=True)[1]]  # a tick with no step repeats t
    cols = {k: np.asarray(log[k], float)[keep] for k in ("x", "y", "theta", "v")}
    t = tm[keep]
    window = scenario.mission.t_int - scenario.controller.intercept_window - _EPS
    truth = scenario.target.motion
    end = len(t)
    for i in np.flatnonzero(t >= window):
        miss = math.hypot(
            cols["x"][i] - truth.position(t[i])[0], cols["y"][i] - truth.position(t[i])[1]
        )
        if miss <= scenario.mission.intercept_radius:
            end = i + 1
            break
    executed = Trajectory(
        t=t[:end],
        x=cols["x"][:end],
        y=cols["y"][:end],
        v=cols["v"][:end],
        theta=cols["theta"][:end],
    )
    metrics = compute_metrics(executed, scenario)
    outcome = (
        "margin_violated"
        if metrics.margin_violations
        else "ok"
        if metrics.intercepted
        else "missed"
    )
    return executed, metrics, outcome


def cmd_timing(log: dict, t_int: Optional[float] = None) -> tuple[float, float]:
    """Mean rate (Hz) and longest gap (s) of the cmd_vel arrivals in a log.

    With ``t_int``, only arrivals from the first one to ``t_int`` s after it count.
    """
    t = np.asarray(log["cmd_t_wall"], float)
    if t_int is not None and t.size:
        t = t[t <= t[0] + t_int]
    if t.size < 2:
        return 0.0, math.inf
    return float((t.size - 1) / (t[-1] - t[0])), float(np.diff(t).max())
