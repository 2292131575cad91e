"""Velocity geometry of the reactive baselines: what a law sees, and collision cones.

* :class:`Situation` -- what a reactive law sees at one instant.
* :func:`collision_cones` -- which obstacles' collision cones contain a velocity
  (Chakravarthy & Ghose, 1998).
* :func:`nearest_admissible` -- the velocity outside every collision cone with the
  heading nearest to a desired one.
* :data:`HEADING_OFFSETS` -- the heading offsets the safety guard of
  :class:`~pursuit_ocp.planning.baselines.reactive.ReactivePlanner` and the
  collision-cone search try, nearest first.

:mod:`~pursuit_ocp.planning.baselines.reactive` re-exports the first three.

Units: s, m, m/s, rad.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Union, cast

import numpy as np
import numpy.typing as npt

from ...model.solution import FloatArray
from ...solvers.base import SIGMA_MAX

__all__ = ["Situation", "collision_cones", "nearest_admissible", "HEADING_OFFSETS"]

#: Heading offsets tried by the guard and the collision-cone search, nearest first, rad.
HEADING_OFFSETS = np.radians(
    np.concatenate([[0.0], np.repeat(np.arange(5, 181, 5), 2) * np.tile([1, -1], 36)])
)


class Situation(NamedTuple):
    """What a reactive law sees at one instant (all SI: s, m, m/s).

    Attributes
    ----------
    t, t_go : float
        Time, and time left to T_int.
    p : ndarray, shape (2,)
        Pursuer position.
    q, q_dot : ndarray, shape (2,)
        Predicted target position and velocity at ``t``.
    q_end : ndarray, shape (2,)
        Predicted target position at T_int (the rendezvous point).
    obstacles, obstacle_vel : ndarray, shape (m, 2)
        Predicted obstacle positions and velocities at ``t``.
    margins : ndarray, shape (m,)
        d_i.
    v_max : float
        The velocity barrier.
    """

    t: float
    t_go: float
    p: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_end: np.ndarray
    obstacles: np.ndarray
    obstacle_vel: np.ndarray
    margins: np.ndarray
    v_max: float


#: What :func:`collision_cones` returns for candidates of shape (n, 2).
_Hits = npt.NDArray[np.bool_]


def collision_cones(
    s: Situation, u: npt.ArrayLike, rho0: float, buffer: float, relative: bool = True
) -> Union[bool, _Hits]:
    """Which obstacles' collision cones contain the velocity ``u`` (or candidates).

    After Chakravarthy & Ghose (1998), "Obstacle avoidance in a dynamic
    environment: a collision cone approach", IEEE Trans. SMC-A 28(5). With
    ``r_i = o_i - p`` and ``w = u - o_dot_i`` (``w = u`` when ``relative`` is
    False), obstacle i threatens when it is inside the region of influence
    (``|r_i| - d_i <= rho0``), ``w`` closes on it (``w . r_i > 0``) and ``w``
    lies inside the cone of half-angle ``alpha_i = asin(min(1, (d_i + buffer) / |r_i|))``
    around ``r_i``: ``angle(w, r_i) < alpha_i``.

    Parameters
    ----------
    s : Situation
    u : ndarray, shape (2,) or (n, 2)
        Candidate pursuer velocities, m/s.
    rho0, buffer : float
        Region of influence (clearance beyond the margin) and extra cone radius, m.
    relative : bool
        Use the relative velocity (moving obstacles) or ``u`` itself.

    Returns
    -------
    bool, or ndarray of bool, shape (n,)
        True where ``u`` is inside at least one cone.
    """
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:  # one velocity: plain floats (the hot path)
        ux, uy = float(u[0]), float(u[1])
        px, py = float(s.p[0]), float(s.p[1])
        for (ox, oy), (vx, vy), d in zip(
            s.obstacles.tolist(), s.obstacle_vel.tolist(), s.margins.tolist()
        ):
            rx, ry = ox - px, oy - py
            dist = math.hypot(rx, ry)
            if dist - d > rho0 or dist < 1e-12:
                continue
            wx, wy = (ux - vx, uy - vy) if relative else (ux, uy)
            wn = math.hypot(wx, wy)
            alpha = math.asin(min(1.0, (d + buffer) / dist))
            if wn > 1e-9 and (wx * rx + wy * ry) / (wn * dist) > math.cos(alpha):
                return True
        return False
    hit = np.zeros(u.shape[0], dtype=bool)
    for o, od, d in zip(s.obstacles, s.obstacle_vel, s.margins):
        r = o - s.p
        dist = math.hypot(r[0], r[1])
        if dist - d > rho0 or dist < 1e-12:
            continue
        alpha = math.asin(min(1.0, (d + buffer) / dist))
        w = u - od if relative else u
        wn = np.hypot(w[:, 0], w[:, 1])
        cos_ang = (w @ r) / np.maximum(wn * dist, 1e-12)
        hit |= (wn > 1e-9) & (cos_ang > math.cos(alpha))
    return hit


def nearest_admissible(
    s: Situation, u: np.ndarray, rho0: float, buffer: float, relative: bool = True
) -> tuple[np.ndarray, bool]:
    """The velocity outside every collision cone with the heading nearest to ``u``'s.

    Candidates keep the speed ``|u|``: for each threatening cone, the two
    velocities whose relative velocity runs along a cone edge (solving
    ``|o_dot_i + l e(beta_i +- alpha_i)| = |u|`` for ``l > 0``); the admissible
    one nearest in heading is taken. If none is admissible, 5 deg steps at
    ``|u|``, ``|u| / 2`` and ``v_max`` are tried, then a stop. Returns
    ``(velocity, changed)``.
    """
    speed = math.hypot(u[0], u[1])
    if speed < 1e-12 or not collision_cones(s, u, rho0, buffer, relative):
        return u, False
    cands: list[FloatArray] = []
    for o, od, d in zip(s.obstacles, s.obstacle_vel, s.margins):
        r = o - s.p
        dist = math.hypot(r[0], r[1])
        if dist - d > rho0 or dist < 1e-12:
            continue
        beta = math.atan2(r[1], r[0])
        alpha = math.asin(min(1.0, (d + buffer) / dist)) + 1e-6
        od = od if relative else np.zeros(2)
        for edge in (beta + alpha, beta - alpha):
            e = np.array([math.cos(edge), math.sin(edge)])
            b = float(od @ e)
            disc = b * b - float(od @ od) + speed * speed
            if disc >= 0 and -b + math.sqrt(disc) > 0:
                cands.append(od + (-b + math.sqrt(disc)) * e)
    theta_u = math.atan2(u[1], u[0])
    if cands:
        stacked = np.array(cands)
        ok = ~cast(_Hits, collision_cones(s, stacked, rho0, buffer, relative))  # (n, 2) in
        if ok.any():
            turn = np.abs(
                (np.arctan2(stacked[:, 1], stacked[:, 0]) - theta_u + math.pi) % (2 * math.pi)
                - math.pi
            )
            turn[~ok] = np.inf
            return stacked[int(np.argmin(turn))], True
    theta = theta_u + HEADING_OFFSETS
    for v in (speed, 0.5 * speed, s.v_max * SIGMA_MAX):
        grid = v * np.column_stack([np.cos(theta), np.sin(theta)])
        ok = ~cast(_Hits, collision_cones(s, grid, rho0, buffer, relative))  # (n, 2) in
        if ok.any():
            return grid[int(np.argmax(ok))], True
    return np.zeros(2), True
