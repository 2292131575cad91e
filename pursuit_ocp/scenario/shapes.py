"""Obstacle shapes (``obstacles[i].shape``) and their representative circles.

The paper takes "the representative obstacle to be a convex planar object
completely containing the actual obstacle" and circles it (Sec. 2). A
:class:`Shape` is given in the obstacle's body frame, around the point its
``motion`` moves: a polygon (its convex hull is used), a box (full side
lengths) or an ellipse (semi-axes). Its representative circle is the
**minimum enclosing circle** (:func:`min_enclosing_circle`, Welzl's
algorithm; exact for an ellipse: its centre, radius the larger semi-axis).

The shape is fixed in the world (``orientation: fixed``, turned by
``orientation_deg``) or turns with the direction of motion (``orientation:
heading``; it keeps its last heading while the obstacle stands).
:class:`ShapeCentre` is the law of the circle's centre, the point every
planner, metric and prediction works with. Units: m, s, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from .motion import MotionLaw

__all__ = [
    "Shape",
    "ShapeCentre",
    "convex_hull",
    "min_enclosing_circle",
    "motion_heading",
    "ORIENTATIONS",
    "ELLIPSE_SIDES",
]

#: ``shape.orientation``: fixed in the world, or along the direction of motion.
ORIENTATIONS = ("fixed", "heading")
#: Sides of the polygon circumscribing an ellipse where a polygon is needed (the
#: clearance, the plots): it lies outside the ellipse by at most
#: ``max(a, b) * (1 / cos(pi / ELLIPSE_SIDES) - 1)`` (2e-5 max(a, b)).
ELLIPSE_SIDES = 512
#: Below this speed (m/s) a law stands still and its shape keeps its last heading.
_STILL = 1e-6
#: Time step of the search for the last heading while standing, s.
_HEADING_STEP = 0.01

FloatArray = npt.NDArray[np.float64]


def convex_hull(points: npt.ArrayLike) -> FloatArray:
    """The convex hull of planar points, counter-clockwise, without collinear points.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        m.

    Returns
    -------
    ndarray, shape (k, 2)
        Andrew's monotone chain; fewer than 3 rows when the points are collinear.
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float)})
    if len(pts) < 3:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def _circle2(a: FloatArray, b: FloatArray) -> tuple[FloatArray, float]:
    centre = 0.5 * (a + b)
    return centre, 0.5 * float(np.hypot(*(a - b)))


def _circle3(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, float]:
    """The circumcircle of three points (the widest pair's circle if they are collinear)."""
    bx, by = b - a
    cx, cy = c - a
    det = 2.0 * (bx * cy - by * cx)
    scale = max(bx * bx + by * by, cx * cx + cy * cy)
    if abs(det) <= 1e-14 * scale:
        pairs = [_circle2(a, b), _circle2(a, c), _circle2(b, c)]
        return max(pairs, key=lambda pr: pr[1])
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    ux = (cy * b2 - by * c2) / det
    uy = (bx * c2 - cx * b2) / det
    return a + np.array([ux, uy]), float(math.hypot(ux, uy))


def min_enclosing_circle(points: npt.ArrayLike, seed: int = 0) -> tuple[FloatArray, float]:
    """The smallest circle containing every point (Welzl's algorithm).

    The randomised incremental form of Welzl (1991): the points in a random
    order (from ``seed``, so the result is reproducible), the circle grown
    only when a point falls outside, through that point and then through up
    to two more; expected O(n).

    Parameters
    ----------
    points : array_like, shape (n, 2), n >= 1
        m.
    seed : int, optional
        Seed of the shuffle.

    Returns
    -------
    centre : ndarray, shape (2,)
        m.
    radius : float
        m.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        raise ValueError("min_enclosing_circle needs at least one point")
    pts = pts[np.random.default_rng(seed).permutation(pts.shape[0])]
    tol = 1e-12 * max(1.0, float(np.max(np.abs(pts))))

    def outside(c: tuple[FloatArray, float], p: FloatArray) -> bool:
        return float(np.hypot(*(p - c[0]))) > c[1] + tol

    circle: tuple[FloatArray, float] = (pts[0].copy(), 0.0)
    for i in range(1, pts.shape[0]):
        if not outside(circle, pts[i]):
            continue
        circle = (pts[i].copy(), 0.0)
        for j in range(i):
            if not outside(circle, pts[j]):
                continue
            circle = _circle2(pts[i], pts[j])
            for k in range(j):
                if outside(circle, pts[k]):
                    circle = _circle3(pts[i], pts[j], pts[k])
    return circle


def motion_heading(law: MotionLaw, t: npt.ArrayLike, initial: float = 0.0) -> FloatArray:
    """The direction of motion of a law at times ``t``, rad.

    While the law stands (speed below 1e-6 m/s) the last heading before is kept
    (searched back on a 0.01 s grid); before it first moves, the heading it first
    moves in; ``initial`` if it never moves by then.

    Parameters
    ----------
    law : MotionLaw
    t : array_like, shape (n,)
        Times >= 0, s.
    initial : float, optional
        rad.

    Returns
    -------
    ndarray, shape (n,)
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    vel = np.atleast_2d(law.velocity_at(t))
    out = np.arctan2(vel[:, 1], vel[:, 0])
    standing = np.hypot(vel[:, 0], vel[:, 1]) <= _STILL
    if not standing.any():
        return out
    t_max = float(np.max(t[standing]))
    grid = np.arange(0.0, t_max + 2 * _HEADING_STEP, _HEADING_STEP)
    gv = np.atleast_2d(law.velocity_at(grid))
    moving = np.hypot(gv[:, 0], gv[:, 1]) > _STILL
    gh = np.arctan2(gv[:, 1], gv[:, 0])
    last = np.maximum.accumulate(np.where(moving, np.arange(grid.size), -1))
    first = gh[int(np.argmax(moving))] if moving.any() else initial
    k = np.clip(np.searchsorted(grid, t[standing], side="right") - 1, 0, grid.size - 1)
    out[standing] = np.where(last[k] >= 0, gh[np.maximum(last[k], 0)], first)
    return out


def _rotate(points: FloatArray, angle: FloatArray) -> FloatArray:
    """Body-frame ``points`` (k, 2) turned by each angle (n,): shape (n, k, 2)."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    x, y = points[None, :, 0], points[None, :, 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


@dataclass(frozen=True)
class Shape:
    """A convex obstacle shape in its body frame, with its representative circle.

    Attributes
    ----------
    kind : {'polygon', 'box', 'ellipse'}
    vertices : tuple of (x, y)
        The convex outline, counter-clockwise, m (an ellipse's circumscribed
        :data:`ELLIPSE_SIDES`-gon).
    axes : (a, b)
        An ellipse's semi-axes along body x and y, m ((0, 0) otherwise).
    orientation : {'fixed', 'heading'}
    angle : float
        The body frame's angle (``fixed``), or its angle from the direction of
        motion (``heading``), rad.
    centre : (x, y)
        The representative circle's centre in the body frame, m.
    radius : float
        r_obs, the representative circle's radius, m.
    """

    kind: str
    vertices: tuple[tuple[float, float], ...]
    centre: tuple[float, float]
    radius: float
    axes: tuple[float, float] = (0.0, 0.0)
    orientation: str = "fixed"
    angle: float = 0.0

    @classmethod
    def make(cls, kind: str, size: Any, orientation: str = "fixed", angle: float = 0.0) -> "Shape":
        """A shape from its description: ``polygon`` points (n, 2), ``box`` (length,
        width) or ``ellipse`` (a, b), in m; the circle is computed here."""
        if kind == "ellipse":
            a, b = (float(v) for v in size)
            k = np.arange(ELLIPSE_SIDES) * 2 * math.pi / ELLIPSE_SIDES
            grow = 1.0 / math.cos(math.pi / ELLIPSE_SIDES)
            outline = np.column_stack([a * grow * np.cos(k), b * grow * np.sin(k)])
            return cls(kind, _pairs(outline), (0.0, 0.0), max(a, b), (a, b), orientation, angle)
        if kind == "box":
            hl, hw = 0.5 * float(size[0]), 0.5 * float(size[1])
            outline = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        else:
            outline = convex_hull(size)
        centre, radius = min_enclosing_circle(outline)
        return cls(
            kind,
            _pairs(outline),
            (float(centre[0]), float(centre[1])),
            float(radius),
            orientation=orientation,
            angle=angle,
        )

    @property
    def outline(self) -> FloatArray:
        """The vertices as an array, shape (k, 2), m (body frame)."""
        return np.array(self.vertices, dtype=float)

    def angles(self, law: MotionLaw, t: npt.ArrayLike) -> FloatArray:
        """The body frame's angle at times ``t`` (n,) when the reference moves by ``law``, rad."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.orientation == "heading":
            return motion_heading(law, t) + self.angle
        return np.full(t.shape, self.angle)

    def world_outline(self, law: MotionLaw, t: npt.ArrayLike) -> FloatArray:
        """The outline in the world at times ``t`` (n,): shape (n, k, 2), m."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ref = np.atleast_2d(law.position(t))
        return ref[:, None, :] + _rotate(self.outline, self.angles(law, t))

    def centre_at(self, law: MotionLaw, t: npt.ArrayLike) -> FloatArray:
        """The representative circle's centre at times ``t`` (n,): shape (n, 2), m."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ref = np.atleast_2d(law.position(t))
        if self.centre == (0.0, 0.0):
            return ref
        return ref + _rotate(np.array([self.centre]), self.angles(law, t))[:, 0, :]


def _pairs(points: FloatArray) -> tuple[tuple[float, float], ...]:
    return tuple((float(x), float(y)) for x, y in points)


@dataclass(frozen=True)
class ShapeCentre(MotionLaw):
    """The law of a shaped obstacle's representative circle centre.

    ``reference`` moves the shape's body-frame origin; the centre is offset
    from it by ``shape.centre``, turning with the shape.
    """

    reference: MotionLaw
    shape: Shape

    @property
    def start(self) -> tuple[float, float]:  # type: ignore[override]
        p = self.shape.centre_at(self.reference, [0.0])[0]
        return (float(p[0]), float(p[1]))

    def position(self, t: npt.ArrayLike) -> FloatArray:
        t_arr = np.asarray(t, dtype=float)
        out = self.shape.centre_at(self.reference, np.atleast_1d(t_arr))
        return out[0] if t_arr.ndim == 0 else out

    def displacement(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = self.position(np.atleast_1d(t)) - np.array(self.start)
        return p[:, 0], p[:, 1]
