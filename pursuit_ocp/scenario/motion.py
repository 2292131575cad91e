"""Motion laws p(t) of targets and obstacles (contract section 1.1).

Every law is frozen data with one method, :meth:`MotionLaw.position`, that
evaluates it on NumPy times. The problem samples the laws numerically
(:class:`pursuit_ocp.model.problem.ProblemData` holds ``position``), so the
metrics, the feasibility checks and every solver share one definition of
each law. Laws are built and validated by :mod:`pursuit_ocp.scenario.laws`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = [
    "MotionLaw",
    "Static",
    "Linear",
    "Arc",
    "Waypoints",
    "Phases",
]


class MotionLaw:
    """A planar trajectory ``p(t)`` for ``t >= 0`` (metres, seconds).

    Subclasses define :meth:`displacement`, the offset from ``start``; a law
    used as a segment of :class:`Phases` is evaluated through its
    displacement alone.
    """

    start: tuple[float, float] = (0.0, 0.0)

    def displacement(
        self, t: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Offset ``p(t) - p(0)``.

        Parameters
        ----------
        t : ndarray, shape (n,)
            Time since the law's own time origin, s.

        Returns
        -------
        tuple of two arrays, each shape (n,)
            The x and y offsets, m.
        """
        raise NotImplementedError

    def position(self, t: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Position at time ``t``.

        Parameters
        ----------
        t : float or array_like of shape (n,)
            Time, s.

        Returns
        -------
        ndarray of shape (n, 2) (shape (2,) for a scalar ``t``)
            Metres.
        """
        t_arr = np.asarray(t, dtype=float)
        dx, dy = self.displacement(np.atleast_1d(t_arr))
        n = np.atleast_1d(t_arr).shape[0]
        out = np.empty((n, 2))
        out[:, 0] = self.start[0] + np.broadcast_to(dx, (n,))
        out[:, 1] = self.start[1] + np.broadcast_to(dy, (n,))
        return out[0] if t_arr.ndim == 0 else out

    def velocity_at(self, t: npt.ArrayLike, dt: float = 1e-6) -> npt.NDArray[np.float64]:
        """Velocity by central difference (one-sided at t = 0), m/s.

        Same shapes as :meth:`position`.
        """
        t = np.asarray(t, dtype=float)
        lo = np.maximum(t - dt, 0.0)
        hi = t + dt
        return (self.position(hi) - self.position(lo)) / (hi - lo)[..., None]


@dataclass(frozen=True)
class Static(MotionLaw):
    """A point at rest: ``p(t) = start``."""

    start: tuple[float, float] = (0.0, 0.0)

    def displacement(
        self, t: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        zero = 0.0 * t
        return zero, zero


@dataclass(frozen=True)
class Linear(MotionLaw):
    """Constant acceleration: ``p(t) = start + v t + a t^2 / 2``.

    Attributes
    ----------
    start : (x, y), m
    velocity : (vx, vy), m/s
    acceleration : (ax, ay), m/s^2
    """

    start: tuple[float, float] = (0.0, 0.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    acceleration: tuple[float, float] = (0.0, 0.0)

    def displacement(
        self, t: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        (vx, vy), (ax, ay) = self.velocity, self.acceleration
        return vx * t + 0.5 * ax * t * t, vy * t + 0.5 * ay * t * t


@dataclass(frozen=True)
class Arc(MotionLaw):
    """Constant speed ``speed`` (m/s) and turn rate ``turn_rate`` (rad/s).

    ``heading`` (rad) is the initial direction of motion; a zero turn rate
    gives a straight line.
    """

    start: tuple[float, float] = (0.0, 0.0)
    speed: float = 0.0
    heading: float = 0.0
    turn_rate: float = 0.0

    def displacement(
        self, t: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        s, h0, w = self.speed, self.heading, self.turn_rate
        if w == 0.0:
            return s * math.cos(h0) * t, s * math.sin(h0) * t
        r = s / w
        return (r * (np.sin(h0 + w * t) - math.sin(h0)), r * (math.cos(h0) - np.cos(h0 + w * t)))


@dataclass(frozen=True)
class Waypoints(MotionLaw):
    """Piecewise linear through ``points`` ``((t, x, y), ...)``, held at the last.

    Times are strictly increasing and start at 0; ``start`` is the first point.
    """

    points: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),)

    # read-only property over MotionLaw's plain attribute: start is derived from points
    @property
    def start(self) -> tuple[float, float]:  # type: ignore[override]
        return (self.points[0][1], self.points[0][2])

    def displacement(
        self, t: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        # Sum of clipped ramps, one per leg: each leg adds its slope times the time spent on it.
        dx = 0.0 * t
        dy = 0.0 * t
        for (t0, x0, y0), (t1, x1, y1) in zip(self.points[:-1], self.points[1:]):
            ramp = np.clip(t, t0, t1) - t0
            dx = dx + (x1 - x0) / (t1 - t0) * ramp
            dy = dy + (y1 - y0) / (t1 - t0) * ramp
        return dx, dy


@dataclass(frozen=True)
class Phase:
    """One segment of :class:`Phases`: ``motion`` runs for ``duration`` s."""

    duration: float
    motion: MotionLaw


@dataclass(frozen=True)
class Phases(MotionLaw):
    """Segments run one after another, each from where the last one ended.

    Segment k's law is evaluated in its own time (from 0 at the segment's
    start); the last segment runs on past its duration.
    """

    start: tuple[float, float] = (0.0, 0.0)
    segments: tuple[Phase, ...] = ()

    def displacement(
        self, t: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        dx = 0.0 * t
        dy = 0.0 * t
        t_begin = 0.0
        for k, seg in enumerate(self.segments):
            last = k == len(self.segments) - 1
            tau = np.clip(t - t_begin, 0.0, math.inf if last else seg.duration)
            sx, sy = seg.motion.displacement(tau)
            dx = dx + sx
            dy = dy + sy
            t_begin += seg.duration
        return dx, dy
