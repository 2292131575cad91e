"""The robot that executes plans in closed loop: an interface and a simulated unicycle.

:class:`Robot` is what the shrinking-horizon controller talks to -- apply a
velocity command ``(v, omega)``, read the pose estimate, advance time, collect
camera measurements -- so a network bridge to a real or remote robot can stand
in for :class:`SimulatedUnicycle` without the controller noticing.
:class:`PIDTracker` is the low-level loop that turns the planned reference,
sampled at the current time, into velocity commands (the paper's "server"
side, Sec. 4.2); it runs in the controller's process at every control step.

Units: m, s, rad; poses are ``(x, y, theta)``.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections import deque
from typing import NamedTuple, Optional

import numpy as np

from ..scenario import registry
from ..scenario.config import PIDGains, RobotConfig, Scenario
from ..scenario.motion import MotionLaw

__all__ = ["Measurement", "Robot", "SimulatedUnicycle", "PIDTracker", "wrap_angle"]

_EPS = 1e-9
registry.register("robot.kind", ("unicycle",))     # SimulatedUnicycle


def wrap_angle(a):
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
    position: np.ndarray


class Robot(ABC):
    """What the controller needs from a robot (simulated, or bridged over a network).

    Attributes
    ----------
    max_speed : float
        Saturation speed, m/s; commands are clipped into ``[0, max_speed]``.
    max_turn_rate : float
        Saturation turn rate, rad/s; commands are clipped into ``[-max, max]``.
    """

    max_speed: float
    max_turn_rate: float

    @property
    @abstractmethod
    def time(self) -> float:
        """The robot's clock, s (0 at the start of the mission)."""

    @abstractmethod
    def pose(self) -> np.ndarray:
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

    def true_state(self) -> np.ndarray:
        """``(x, y, theta, v)``, shape (4,): ground truth where known (simulation),
        else the robot's best estimate. Used to log what was executed; this default
        reports the pose estimate with v = 0, so a bridge should override it with
        the speed its robot reports."""
        x, y, th = self.pose()
        return np.array([x, y, th, 0.0])

    def saturate(self, v: float, omega: float) -> tuple[float, float]:
        """Clip a command into the limits; non-finite values become 0."""
        v = float(v) if math.isfinite(v) else 0.0
        omega = float(omega) if math.isfinite(omega) else 0.0
        return (min(max(v, 0.0), self.max_speed),
                min(max(omega, -self.max_turn_rate), self.max_turn_rate))


class SimulatedUnicycle(Robot):
    """A unicycle with saturation, an acceleration limit, noisy odometry and a camera.

    Plant: ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = omega``; the
    speed moves towards the command by at most ``max_acceleration * dt`` per
    step. Odometry integrates the speed and turn rate plus white noise
    (stds ``odometry_speed_std`` m/s, ``odometry_turn_std`` rad/s per step)
    into the pose estimate, which therefore drifts. The camera captures the
    target and every obstacle at ``t = 0, T_s, 2 T_s, ...`` with Gaussian
    noise (std ``camera_std`` m per axis); a frame is delivered
    ``camera_latency`` s after its capture, except the first one, which the
    mission waits for (delivered at t = 0). Every random draw comes from one
    ``numpy.random.Generator`` seeded with ``config.seed``.

    Parameters
    ----------
    start : array_like, shape (2,)
        Initial position, m.
    heading : float
        Initial heading, rad.
    config : RobotConfig
    target : MotionLaw
        The target's true motion (what the camera sees).
    obstacles : sequence of (name, MotionLaw)
    sample_period : float
        Camera period, s.
    """

    def __init__(self, start, heading: float, config: RobotConfig, target: MotionLaw,
                 obstacles=(), sample_period: float = 0.4):
        self.config = config
        self.max_speed = float(config.max_speed)
        self.max_turn_rate = float(config.max_turn_rate)
        self._rng = np.random.default_rng(config.seed)
        self._state = np.array([*np.asarray(start, dtype=float), float(heading), 0.0])
        self._estimate = self._state[:3].copy()
        self._t = 0.0
        self._cmd = (0.0, 0.0)
        self._objects = [("target", "", target)] + [("obstacle", n, law) for n, law in obstacles]
        self._period = float(sample_period)
        self._n_captured = 0
        self._pending: deque = deque()          # (delivery time, Measurement)
        self._capture(0.0, delivery=0.0)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> "SimulatedUnicycle":
        """The simulated robot of a scenario (its ``robot`` and ``controller`` sections)."""
        return cls(scenario.pursuer.start, scenario.pursuer.heading, scenario.robot,
                   scenario.target.motion, [(o.name, o.motion) for o in scenario.obstacles],
                   sample_period=scenario.controller.sample_period)

    # -- Robot interface ----------------------------------------------------
    @property
    def time(self) -> float:
        return self._t

    def pose(self) -> np.ndarray:
        return self._estimate.copy()

    def true_state(self) -> np.ndarray:
        return self._state.copy()

    def command(self, v: float, omega: float) -> tuple[float, float]:
        self._cmd = self.saturate(v, omega)
        return self._cmd

    def advance(self, dt: float) -> None:
        if not dt > 0:
            return
        cfg = self.config
        x, y, th, v = self._state
        v_cmd, w = self._cmd
        dv = float(np.clip(v_cmd - v, -cfg.max_acceleration * dt, cfg.max_acceleration * dt))
        v_new = v + dv
        v_avg = 0.5 * (v + v_new)
        self._state = np.array([x + v_avg * dt * math.cos(th + 0.5 * w * dt),
                                y + v_avg * dt * math.sin(th + 0.5 * w * dt),
                                float(wrap_angle(th + w * dt)), v_new])
        v_odo = v_avg + cfg.odometry_speed_std * self._rng.standard_normal()
        w_odo = w + cfg.odometry_turn_std * self._rng.standard_normal()
        ex, ey, eth = self._estimate
        self._estimate = np.array([ex + v_odo * dt * math.cos(eth + 0.5 * w_odo * dt),
                                   ey + v_odo * dt * math.sin(eth + 0.5 * w_odo * dt),
                                   float(wrap_angle(eth + w_odo * dt))])
        self._t = round(self._t + dt, 12)     # no drift of the clock over many steps
        while (self._n_captured * self._period) <= self._t + _EPS:
            tc = self._n_captured * self._period
            self._capture(tc, delivery=tc + cfg.camera_latency)

    def measurements(self) -> list[Measurement]:
        out = []
        while self._pending and self._pending[0][0] <= self._t + _EPS:
            out.append(self._pending.popleft()[1])
        return out

    # -- camera ---------------------------------------------------------------
    def _capture(self, tc: float, delivery: float) -> None:
        for kind, name, law in self._objects:
            noise = self.config.camera_std * self._rng.standard_normal(2)
            self._pending.append((delivery, Measurement(tc, kind, name,
                                                        law.position(tc) + noise)))
        self._n_captured += 1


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

    def __call__(self, pose, ref: dict, dt: float) -> tuple[float, float]:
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
        v = (vr + g.kp_v * e_along + g.ki_v * self._i_v + g.kd_v * d_along) \
            * max(0.0, math.cos(e_th))
        w = g.kp_w * e_th + g.ki_w * self._i_w + g.kd_w * d_th
        return (min(max(v, 0.0), self.max_speed),
                min(max(w, -self.max_turn_rate), self.max_turn_rate))
