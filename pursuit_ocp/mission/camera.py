"""A simulated overhead camera: ground truth plus Gaussian noise, at a period, with latency.

:class:`SimulatedCamera` is the camera of
:class:`~pursuit_ocp.mission.plant.SimulatedUnicycle` and of the UDP client
(:class:`~pursuit_ocp.bridge.udp_robot.UdpRobot`, whose robot has no camera of its
own). It captures the target and every obstacle at ``t = 0, T_s, 2 T_s, ...``
(``T_s = period``), each position with independent Gaussian noise of std
``std`` m per axis, and delivers a frame ``latency`` s after its capture --
except the first frame, which the mission waits for: it is captured when the
camera is made and delivered at t = 0.

With ``lead_in`` k > 0 the camera has also been watching before the mission
(``controller.lead_in_frames``): frames captured at ``-k T_s, ..., -T_s`` are
delivered at t = 0 with the first, so the first plan knows each object's
velocity (the paper's intent is "extrapolating the navigation history"; a robot
does not start a pursuit blind). Before t = 0 an object is taken to move at its
initial velocity, ``p(t) = p(0) + v(0) t`` (the motion laws are defined from
t = 0). Their noise comes from a generator spawned from ``rng``, so the draws
of the frames from t = 0 on are the same whatever ``lead_in``.

API (times in s, positions in m)::

    camera = SimulatedCamera(objects, period=T_s, std=sigma, latency=L, rng=rng, lead_in=k)
    camera = SimulatedCamera.from_scenario(scenario, rng=None)   # rng: seed robot.seed
    camera.capture_until(t)      # capture every frame due by t (draws noise from rng)
    camera.deliver(t)            # -> [Measurement, ...] delivered by t, oldest first
    camera.take(t)               # capture_until(t), then deliver(t)
    camera.last_target           # latest delivered target position, (2,) or None

The noise is drawn from the ``numpy.random.Generator`` passed in, two draws
(x, y) per object per frame, objects in order, so a robot that shares its
generator with the camera gets one reproducible sequence of draws: the order
of :meth:`SimulatedCamera.capture_until` calls among its own draws decides it.
"""

from __future__ import annotations

from collections import deque
from typing import Optional, Sequence

import numpy as np

from ..scenario.config import Scenario
from ..scenario.motion import MotionLaw
from .robot import Measurement

__all__ = ["SimulatedCamera"]

_EPS = 1e-9


class SimulatedCamera:
    """Noisy, delayed, periodic position measurements of objects that move by known laws.

    Parameters
    ----------
    objects : sequence of (kind, name, MotionLaw)
        What the camera sees, in capture order: ``kind`` is ``'target'`` or
        ``'obstacle'``, ``name`` the obstacle name (``''`` for the target),
        the law the true motion.
    period : float
        Capture period, s.
    std : float
        Noise std per axis, m.
    latency : float
        Delay from capture to delivery, s (not for the first frame).
    rng : numpy.random.Generator
        Source of the noise; may be shared with the robot.
    lead_in : int
        Frames captured before t = 0, at ``-lead_in T_s, ..., -T_s``, delivered at t = 0.

    Attributes
    ----------
    last_target : ndarray, shape (2,), or None
        The latest target position delivered, m (None before the first delivery).
    """

    def __init__(
        self,
        objects: Sequence[tuple[str, str, MotionLaw]],
        *,
        period: float,
        std: float,
        latency: float,
        rng: np.random.Generator,
        lead_in: int = 0,
    ):
        self._objects = list(objects)
        self._period, self._std, self._latency = float(period), std, latency
        self._rng = rng
        self._n_captured = 0
        self._pending: deque = deque()  # (delivery time, Measurement)
        self.last_target: Optional[np.ndarray] = None
        if isinstance(lead_in, bool) or not isinstance(lead_in, int) or lead_in < 0:
            raise ValueError(f"lead_in must be a non-negative integer, got {lead_in!r}")
        if lead_in > 0:
            self._lead_in(lead_in, rng.spawn(1)[0])
        self._capture(0.0, delivery=0.0)  # the first frame: the mission waits for it

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, rng: Optional[np.random.Generator] = None
    ) -> "SimulatedCamera":
        """The camera of a scenario: its target and obstacles, ``controller.sample_period``,
        ``robot.camera_std``, ``robot.camera_latency`` and ``controller.lead_in_frames``;
        ``rng`` defaults to a generator seeded with ``robot.seed``."""
        cfg = scenario.robot
        objects = [("target", "", scenario.target.motion)] + [
            ("obstacle", o.name, o.motion) for o in scenario.obstacles
        ]
        rng = np.random.default_rng(cfg.seed) if rng is None else rng
        return cls(
            objects,
            period=scenario.controller.sample_period,
            std=cfg.camera_std,
            latency=cfg.camera_latency,
            rng=rng,
            lead_in=scenario.controller.lead_in_frames,
        )

    def capture_until(self, t: float) -> None:
        """Capture every frame whose capture time is at most ``t`` s (and not yet taken)."""
        while (self._n_captured * self._period) <= t + _EPS:
            tc = self._n_captured * self._period
            self._capture(tc, delivery=tc + self._latency)

    def deliver(self, t: float) -> list[Measurement]:
        """The captured measurements delivered by ``t`` s and not yet returned, oldest first."""
        out = []
        while self._pending and self._pending[0][0] <= t + _EPS:
            out.append(self._pending.popleft()[1])
        for m in out:
            if m.kind == "target":
                self.last_target = m.position
        return out

    def take(self, t: float) -> list[Measurement]:
        """:meth:`capture_until` then :meth:`deliver` at ``t`` s."""
        self.capture_until(t)
        return self.deliver(t)

    def _lead_in(self, frames: int, rng: np.random.Generator) -> None:
        """The frames before t = 0, each object at its initial velocity then."""
        for j in range(frames, 0, -1):
            tc = -j * self._period
            for kind, name, law in self._objects:
                noise = self._std * rng.standard_normal(2)
                at = law.position(0.0) + law.velocity_at(0.0) * tc
                self._pending.append((0.0, Measurement(tc, kind, name, at + noise)))

    def _capture(self, tc: float, delivery: float) -> None:
        for kind, name, law in self._objects:
            noise = self._std * self._rng.standard_normal(2)
            self._pending.append((delivery, Measurement(tc, kind, name, law.position(tc) + noise)))
        self._n_captured += 1
