"""What the client knows of the robot's tracking: the plan pieces it sends, the pose it infers.

:func:`plan_piece` cuts the PLAN datagram that carries the reference from just
before now to ``robot.plan_window`` s ahead. :func:`dead_reckon` brings the
latest FEEDBACK up to now, as :class:`~pursuit_ocp.bridge.udp_robot.UdpRobot`
plans from it: the reported state moved along the plan the robot is following
until its watchdog would have tripped, then along a braking ramp (at most 3 s
past the report). Pure code: no sockets and no clocks. Units: s, m, rad, m/s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Optional

import numpy as np

from ..model.solution import Trajectory
from ..scenario.config import RobotConfig
from .messages import MAX_SAMPLES, Feedback, Mode, Plan

__all__ = ["plan_piece", "dead_reckon", "SAMPLE_SPACING"]

#: Spacing of the reference samples in a PLAN datagram (at least), s.
SAMPLE_SPACING = 0.05
_LEAD = 0.1  # each PLAN starts this long before "now" (latency), s
_REST = 1e-3


def plan_piece(
    plan_id: int, reference: Trajectory, v_cap: float, t: float, *, window: float, max_speed: float
) -> Plan:
    """The PLAN message carrying a reference from just before ``t`` to ``window`` s ahead.

    Parameters
    ----------
    plan_id : int
        The plan's id (u32).
    reference : Trajectory
        The plan, in mission time.
    v_cap : float
        Its speed limit, m/s (``inf``: ``max_speed``).
    t : float
        Mission time now, s (the message's ``t_base``).
    window : float
        How far ahead of ``t`` the samples reach, s (``robot.plan_window``).
    max_speed : float
        The robot's speed limit, m/s.

    Returns
    -------
    Plan
        Samples ``SAMPLE_SPACING`` s apart or closer (at most ``MAX_SAMPLES``),
        from ``t - 0.1`` s to ``t + window`` (clipped to the reference's span),
        speeds clipped at 0; the robot's checks accept it.
    """
    t1 = min(reference.t[-1], max(t, reference.t[0]) + window)
    t0 = min(max(reference.t[0], t - _LEAD), t1)
    n = int(min(MAX_SAMPLES, math.ceil((t1 - t0) / SAMPLE_SPACING) + 1))
    n = n if t1 - t0 >= 1e-3 else 1
    times = np.linspace(t0, t1, n) if n > 1 else np.array([t1])
    s = reference.sample(times)
    samples = np.column_stack([times, s["x"], s["y"], s["theta"], np.maximum(s["v"], 0.0)])
    cap = v_cap if math.isfinite(v_cap) else max_speed
    return Plan(plan_id, float(max(cap, 0.0)), float(t), samples)


def dead_reckon(
    fb: Feedback,
    t: float,
    plans: Mapping[int, tuple[Trajectory, float]],
    epoch: Optional[float],
    cfg: RobotConfig,
) -> np.ndarray:
    """``(x, y, theta, v)`` at mission time ``t`` from the FEEDBACK ``fb``.

    Parameters
    ----------
    fb : Feedback
        The latest valid FEEDBACK.
    t : float
        Mission time, s.
    plans : mapping
        Plan id -> ``(reference, v_cap)`` of the plans handed to the robot.
    epoch : float or None
        Monotonic time of mission t = 0 (set before any plan is stored).
    cfg : RobotConfig
        ``watchdog_timeout`` and ``stop_deceleration``.

    Returns
    -------
    ndarray, shape (4,)
        The reported state when it is not older than ``t`` or the robot is at rest;
        else moved along the plan it tracks until its watchdog would have tripped,
        then along the braking ramp (dead reckoning no further than 3 s).
    """
    p, th, v = np.array([fb.x, fb.y]), fb.theta, max(fb.v, 0.0)
    tf = fb.t if fb.t >= 0 else t
    if t <= tf or fb.mode in (Mode.IDLE, Mode.STOPPED) or v <= _REST:
        return np.array([*p, th, v])
    t = min(t, tf + 3.0)  # dead reckoning no further than this
    t_follow = tf
    if fb.mode == Mode.TRACKING and fb.plan_id in plans:
        ref = plans[fb.plan_id][0]
        assert epoch is not None  # follow() set it before storing any plan
        trip = min(fb.echo_time - epoch + cfg.watchdog_timeout, ref.t[-1])
        t_follow = min(t, max(trip, tf))
        if t_follow > tf:
            s = ref.sample(np.array([tf, t_follow]))
            p = p + [s["x"][1] - s["x"][0], s["y"][1] - s["y"][0]]
            th, v = float(s["theta"][1]), float(s["v"][1])
    tau = min(t - t_follow, v / cfg.stop_deceleration)  # then the braking ramp
    if tau > 0:
        p = p + (v * tau - 0.5 * cfg.stop_deceleration * tau**2) * np.array(
            [math.cos(th), math.sin(th)]
        )
        v = v - cfg.stop_deceleration * tau
    return np.array([*p, th, max(v, 0.0)])
