"""The robot interface of the closed loop and the low-level tracker.

:class:`Robot` is what the shrinking-horizon controller talks to -- apply a
velocity command ``(v, omega)``, read the pose estimate, advance time, collect
camera measurements -- so a network bridge to a real or remote robot
(:class:`~pursuit_ocp.bridge.udp_robot.UdpRobot`) can stand in for the simulated
:class:`~pursuit_ocp.mission.plant.SimulatedUnicycle` without the controller
noticing. :class:`PIDTracker` is the low-level loop that turns the planned
reference, sampled at the current time, into velocity commands (the paper's
"server" side, Sec. 4.2); it runs in the controller's process at every control
step.

Units: m, s, rad; poses are ``(x, y, theta)``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Iterable, Mapping, NamedTuple, Optional, SupportsFloat

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray
from ..scenario.config import PIDGains

__all__ = ["Measurement", "Robot", "PIDTracker", "wrap_angle"]


def wrap_angle(a: npt.ArrayLike) -> FloatArray:
    """Angle(s) wrapped into ``[-pi, pi)``, rad."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class Measurement(NamedTuple):
    """One camera measurement of one object.

    Attributes
    ----------
    t : float
        Capture time, s (not the delivery time).
    kind : {'target', 'obstacle'}
    name : str
        Obstacle name ('' for the target).
    position : ndarray, shape (2,)
        Measured position, m.
    """

    t: float
    kind: str
    name: str
    position: FloatArray


class Robot(ABC):
    """What the controller needs from a robot (simulated, or bridged over a network).

    Attributes
    ----------
    max_speed : float
        Saturation speed, m/s; commands are clipped into ``[0, max_speed]``.
    max_turn_rate : float
        Saturation turn rate, rad/s; commands are clipped into ``[-max, max]``.
    tracks_plans : bool
        The robot tracks the plan in force itself (a link: UDP, ROS 2), so
        :meth:`command` is only recorded: a correction must reach it as a plan
        (the loop's ``on_plan``). False: :meth:`command` drives it (simulation).
    """

    max_speed: float
    max_turn_rate: float
    tracks_plans: bool = False

    @property
    @abstractmethod
    def time(self) -> float:
        """The robot's clock, s (0 at the start of the mission)."""

    @abstractmethod
    def pose(self) -> FloatArray:
        """The robot's own pose estimate ``(x, y, theta)``, shape (3,)."""

    @abstractmethod
    def command(self, v: float, omega: float) -> tuple[float, float]:
        """Set the velocity command; returns the command actually applied (saturated).

        Non-finite inputs become 0.
        """

    @abstractmethod
    def advance(self, dt: float) -> None:
        """Let ``dt`` seconds pass under the current command."""

    @abstractmethod
    def measurements(self) -> list[Measurement]:
        """Camera measurements delivered since the last call, oldest first."""

    @abstractmethod
    def true_state(self) -> FloatArray:
        """``(x, y, theta, v)``, shape (4,): ground truth where known (simulation),
        else the robot's best estimate, with the speed the robot reports. Used to
        log what was executed."""

    def saturate(self, v: float, omega: float) -> tuple[float, float]:
        """Clip a command into the limits; non-finite values become 0."""
        v = float(v) if math.isfinite(v) else 0.0
        omega = float(omega) if math.isfinite(omega) else 0.0
        return (
            min(max(v, 0.0), self.max_speed),
            min(max(omega, -self.max_turn_rate), self.max_turn_rate),
        )


class PIDTracker:
    """Low-level tracking of the planned reference: pose + reference -> ``(v, omega)``.

    With ``e_along``, ``e_lat`` the position error of the reference point in
    the reference's own frame (m) and ``theta_des = theta_ref + atan(k_lateral
    e_lat)``::

        v     = (v_ref + PID_v(e_along)) * max(0, cos(theta_des - theta))
        omega = PID_w(wrap(theta_des - theta))

    then saturated into ``[0, max_speed]`` and ``[-max_turn_rate, max_turn_rate]``.
    Integrators are clamped (anti-windup); non-finite inputs give a zero command.

    Parameters
    ----------
    gains : PIDGains
    max_speed, max_turn_rate : float
        m/s, rad/s.
    """

    def __init__(self, gains: PIDGains, max_speed: float, max_turn_rate: float):
        self.gains, self.max_speed, self.max_turn_rate = gains, max_speed, max_turn_rate
        self.reset()

    def reset(self) -> None:
        """Clear integrators and derivative memory."""
        self._i_v = self._i_w = 0.0
        self._prev: Optional[tuple[float, float]] = None

    def __call__(
        self, pose: Iterable[SupportsFloat], ref: Mapping[str, SupportsFloat], dt: float
    ) -> tuple[float, float]:
        """The command for the pose ``(x, y, theta)`` and a reference sample.

        Parameters
        ----------
        pose : array_like, shape (3,)
        ref : dict
            ``{'x', 'y', 'theta', 'v'}`` floats, e.g. from ``Trajectory.sample(t)``.
        dt : float
            Control step, s.

        Returns
        -------
        (v, omega) : floats within the limits.
        """
        g = self.gains
        x, y, th = (float(c) for c in pose)
        xr, yr, thr, vr = (float(ref[k]) for k in ("x", "y", "theta", "v"))
        if not all(map(math.isfinite, (x, y, th, xr, yr, thr, vr))):
            self.reset()
            return 0.0, 0.0
        dx, dy = xr - x, yr - y
        e_along = math.cos(thr) * dx + math.sin(thr) * dy
        e_lat = -math.sin(thr) * dx + math.cos(thr) * dy
        e_th = float(wrap_angle(thr + math.atan(g.k_lateral * e_lat) - th))
        d_along = d_th = 0.0
        if self._prev is not None and dt > 0:
            d_along = (e_along - self._prev[0]) / dt
            d_th = float(wrap_angle(e_th - self._prev[1])) / dt
        self._prev = (e_along, e_th)
        self._i_v = float(np.clip(self._i_v + e_along * dt, -0.5, 0.5))
        self._i_w = float(np.clip(self._i_w + e_th * dt, -0.5, 0.5))
        v = (vr + g.kp_v * e_along + g.ki_v * self._i_v + g.kd_v * d_along) * max(
            0.0, math.cos(e_th)
        )
        w = g.kp_w * e_th + g.ki_w * self._i_w + g.kd_w * d_th
        return (
            min(max(v, 0.0), self.max_speed),
            min(max(w, -self.max_turn_rate), self.max_turn_rate),
        )
