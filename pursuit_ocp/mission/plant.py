"""The simulated robot: a unicycle with saturation, noisy odometry and a camera.

:class:`SimulatedUnicycle` is the default :class:`~pursuit_ocp.mission.robot.Robot`
of :func:`~pursuit_ocp.mission.loop.run_mission` (``robot.kind: unicycle``) and
the plant of the UDP robot server. Units: m, s, rad; poses are ``(x, y, theta)``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence, TypeVar

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray
from ..scenario import registry
from ..scenario.config import RobotConfig, Scenario
from ..scenario.motion import MotionLaw
from .camera import SimulatedCamera
from .robot import Measurement, Robot, wrap_angle

__all__ = ["SimulatedUnicycle", "BrakingUnicycle"]

registry.register("robot.kind", ("unicycle",))  # SimulatedUnicycle


#: A SimulatedUnicycle or a subclass (from_scenario builds the class it is called on).
_Plant = TypeVar("_Plant", bound="SimulatedUnicycle")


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
    ``numpy.random.Generator`` seeded with ``config.seed``: the camera
    (:class:`~pursuit_ocp.mission.camera.SimulatedCamera`) shares it and
    captures at the end of each step, after the odometry draws.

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
    lead_in_frames : int
        Camera frames before t = 0 (:class:`~pursuit_ocp.mission.camera.SimulatedCamera`).

    Attributes
    ----------
    camera : SimulatedCamera
        The robot's camera; :meth:`measurements` delivers its frames.
    """

    def __init__(
        self,
        start: npt.ArrayLike,
        heading: float,
        config: RobotConfig,
        target: MotionLaw,
        obstacles: Sequence[tuple[str, MotionLaw]] = (),
        sample_period: float = 0.4,
        lead_in_frames: int = 0,
    ):
        self.config = config
        self.max_speed = float(config.max_speed)
        self.max_turn_rate = float(config.max_turn_rate)
        self._rng = np.random.default_rng(config.seed)
        self._state: FloatArray = np.array([*np.asarray(start, dtype=float), float(heading), 0.0])
        self._estimate: FloatArray = self._state[:3].copy()
        self._t = 0.0
        self._cmd = (0.0, 0.0)
        objects = [("target", "", target)] + [("obstacle", n, law) for n, law in obstacles]
        # the camera draws from the robot's generator: one reproducible sequence of draws
        self.camera = SimulatedCamera(
            objects,
            period=sample_period,
            std=config.camera_std,
            latency=config.camera_latency,
            rng=self._rng,
            lead_in=lead_in_frames,
        )

    @classmethod
    def from_scenario(cls: type[_Plant], scenario: Scenario) -> _Plant:
        """The simulated robot of a scenario (its ``robot`` and ``controller`` sections)."""
        return cls(
            scenario.pursuer.start,
            scenario.pursuer.heading,
            scenario.robot,
            scenario.target.motion,
            [(o.name, o.motion) for o in scenario.obstacles],
            sample_period=scenario.controller.sample_period,
            lead_in_frames=scenario.controller.lead_in_frames,
        )

    # -- Robot interface ----------------------------------------------------
    @property
    def time(self) -> float:
        return self._t

    def pose(self) -> FloatArray:
        return np.copy(self._estimate)  # (ndarray.copy() is Any to mypy for Python 3.10)

    def true_state(self) -> FloatArray:
        return np.copy(self._state)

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
        self._state = np.array(
            [
                x + v_avg * dt * math.cos(th + 0.5 * w * dt),
                y + v_avg * dt * math.sin(th + 0.5 * w * dt),
                float(wrap_angle(th + w * dt)),
                v_new,
            ]
        )
        v_odo = v_avg + cfg.odometry_speed_std * self._rng.standard_normal()
        w_odo = w + cfg.odometry_turn_std * self._rng.standard_normal()
        ex, ey, eth = self._estimate
        self._estimate = np.array(
            [
                ex + v_odo * dt * math.cos(eth + 0.5 * w_odo * dt),
                ey + v_odo * dt * math.sin(eth + 0.5 * w_odo * dt),
                float(wrap_angle(eth + w_odo * dt)),
            ]
        )
        self._t = round(self._t + dt, 12)  # no drift of the clock over many steps
        self.camera.capture_until(self._t)  # after the odometry draws of this step

    def measurements(self) -> list[Measurement]:
        return self.camera.deliver(self._t)


class BrakingUnicycle(SimulatedUnicycle):
    """The simulated unicycle of the robot servers (UDP and ROS 2), which can brake harder
    than it accelerates: while ``braking`` is set, the speed may fall at
    ``brake_deceleration`` (m/s², their watchdog's ``robot.stop_deceleration``) where it
    exceeds ``config.max_acceleration``."""

    braking = False
    brake_deceleration = 0.0

    def advance(self, dt: float) -> None:
        normal = self.config
        if self.braking and self.brake_deceleration > normal.max_acceleration:
            self.config = replace(normal, max_acceleration=self.brake_deceleration)
        try:
            super().advance(dt)
        finally:
            self.config = normal
