"""Entering the domain of the condensed problem from a guess outside it.

A guess through an obstacle, or faster than the velocity barrier, has no finite
cost: Newton's method (:mod:`pursuit_ocp.solvers.newton`) cannot start there.
:func:`enter_domain` solves it by continuation in the bounds instead, moving the
margins and the barrier back to the true ones round by round.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .base import SIGMA_MAX
from .condensed import CondensedFunctions
from ..model.problem import ProblemData

__all__ = [
    "enter_domain",
    "GUESS_SPEEDS",
    "MARGIN_GROWTH",
    "MARGIN_ROUNDS",
    "MIN_SPEED_DROP",
    "LEAPS",
]

#: A guess outside the domain is entered by continuation only if it moves faster
#: than the first fraction of v_max (slower may mean waiting); the continuation's
#: velocity barrier starts with the guess's fastest interval at the second.
GUESS_SPEEDS = (0.02, 0.9)
#: Margin continuation: each round closes this fraction of the gap between the
#: margin in force and the path's clearance, for at most this many rounds.
MARGIN_GROWTH, MARGIN_ROUNDS = 0.8, 40
#: A raised velocity barrier that falls by less than this fraction in a round is stalling.
MIN_SPEED_DROP = 0.05
#: The multiples of the last round's change a round tries to leap by, longest first.
LEAPS = (8.0, 4.0, 2.0)


def enter_domain(
    iterate: Callable,
    fns: CondensedFunctions,
    X0: np.ndarray,
    data: ProblemData,
    ref: np.ndarray,
    budget: int,
    safety_epsilon: float,
) -> tuple[np.ndarray, str, bool, int]:
    """Solve from a guess outside the domain, by continuation in the bounds.

    Every margin is shrunk below the path's clearance of that obstacle
    (midpoints, and nodes when they have bounds) and the velocity barrier raised above its
    fastest interval; the problem is solved loosely, and the bounds are
    moved back towards the true ones (each round by :data:`MARGIN_GROWTH`
    of the room the new path leaves) until they are the true ones. The
    path deforms continuously, so it stays in the homotopy class of the
    guess. A guess crawling slower than :data:`GUESS_SPEEDS` somewhere is
    not taken (near the kink of a standstill).

    Parameters
    ----------
    iterate : callable
        ``iterate(P, tolerance=..., max_iter=...) -> (P, status, converged, steps)``,
        damped Newton on ``fns`` from interior nodes P (2(N-1),) m
        (:meth:`~pursuit_ocp.solvers.newton.CondensedNewton` uses its own).
    fns : CondensedFunctions
        Holds the instance in ``fns.par`` (the standing set included); its margins and
        v_max are moved during the continuation and restored at the end.
    X0 : ndarray, shape (2, N+1)
        The guess, m.
    data : ProblemData
    ref : ndarray, shape (2(1+m), 2N+1)
        The reference samples, m.
    budget : int
        Most Newton steps in all.
    safety_epsilon : float
        ε of the margin bounds, m^2.

    Returns
    -------
    P : ndarray, shape (2(N-1),)
    status : str
    converged : bool
    steps : int
    """
    m, N = data.n_obstacles, X0.shape[1] - 1
    X = np.array(X0, dtype=float)
    X[:, 0], X[:, -1] = data.start, ref[0:2, -1]
    path = _Path(
        data,
        ref[0:2, -1],
        fns.par[fns.moving_slots] > 0.5,
        (data.t_final - data.t0) / N,
        ref[2:].reshape(m, 2, 2 * N + 1),
    )
    speed = np.hypot(*np.diff(X, axis=1))[path.moving] / path.h / data.v_max
    if speed.size and speed.min() < GUESS_SPEEDS[0]:
        return X0[:, 1:-1].ravel(order="F"), "guess outside the domain", False, 0
    floor = 2 * safety_epsilon
    P = X[:, 1:-1].ravel(order="F")
    margin_sq = np.minimum(data.margins**2, path.clearance(X, nodes=fns.hard_margins) - floor)
    v_cur = max(data.v_max, path.fastest(X) / GUESS_SPEEDS[1])
    if np.any(margin_sq < 0) or not np.all(np.isfinite(margin_sq)):
        return P, "guess outside the domain", False, 0
    return _rounds(iterate, fns, path, P, margin_sq, v_cur, budget, floor)


def _grown(
    fns: CondensedFunctions,
    path: "_Path",
    Y: np.ndarray,
    margin_sq: np.ndarray,
    true_sq: np.ndarray,
    v_cur: float,
    floor: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The next round's margins (m,) m^2 and interior nodes (2(N-1),) from nodes Y.

    The margins grow by :data:`MARGIN_GROWTH` of the room the midpoints leave (their
    barriers push them out), and nodes inside a grown margin are pushed out onto it,
    if that point is in the domain; else they grow by the room nodes and midpoints
    leave (a node pressing its bound then holds its obstacle's margin). Without node
    bounds (barrier-only) only the midpoints count, and the nodes stay."""
    grown = np.minimum(
        true_sq,
        margin_sq
        + MARGIN_GROWTH * np.maximum(path.clearance(Y, nodes=False) - floor - margin_sq, 0.0),
    )
    if not fns.hard_margins:
        return Y[:, 1:-1].ravel(order="F"), grown
    Z = path.pushed(Y, grown + floor)[:, 1:-1].ravel(order="F")
    if _in_domain(fns, Z, grown, v_cur):
        return Z, grown
    gap = path.clearance(Y) - floor - margin_sq
    grown = np.minimum(true_sq, margin_sq + MARGIN_GROWTH * np.maximum(gap, 0.0))
    return Y[:, 1:-1].ravel(order="F"), grown


@dataclass(frozen=True)
class _Path:
    """What the continuation measures on a path: speeds and clearances."""

    data: ProblemData
    end: np.ndarray  # (2,) the target at t_final, m
    moving: np.ndarray  # (N,) bool, the intervals that move
    h: float  # interval length, s
    obstacles: np.ndarray  # (m, 2, 2N+1) obstacle positions on the half-grid, m

    def fastest(self, Y: np.ndarray) -> float:
        """The fastest moving interval of nodes Y (2, N+1), m/s."""
        speed = np.hypot(*np.diff(Y, axis=1))[self.moving] / self.h
        return float(speed.max()) if speed.size else 0.0

    def nodes(self, P: np.ndarray) -> np.ndarray:
        """All nodes (2, N+1) from the interior ones P (2(N-1),), m."""
        return np.column_stack([self.data.start, P.reshape(2, -1, order="F"), self.end])

    def clearance(self, Y: np.ndarray, nodes: bool = True) -> np.ndarray:
        """(m,) squared distance to each obstacle over the midpoints and (``nodes``)
        nodes 1..N of Y (2, N+1), m^2."""
        N = Y.shape[1] - 1
        pts = np.empty((2, 2 * N + 1))
        pts[:, 0::2], pts[:, 1::2] = Y, 0.5 * (Y[:, :-1] + Y[:, 1:])
        cols = slice(1, None) if nodes else slice(1, None, 2)
        return np.min(
            np.sum((pts[None, :, cols] - self.obstacles[:, :, cols]) ** 2, axis=1), axis=1
        )

    def pushed(self, Y: np.ndarray, radius_sq: np.ndarray) -> np.ndarray:
        """Y (2, N+1) with every interior node inside an obstacle's ``radius_sq`` (m,)
        m^2 moved radially out onto it (nodes have hard bounds, no barrier to push them)."""
        Y = Y.copy()
        obs = self.obstacles[:, :, 2:-1:2]  # (m, 2, N-1) at the interior nodes
        for i in range(obs.shape[0]):
            rel = Y[:, 1:-1] - obs[i]
            dist = np.hypot(*rel)
            inside = dist**2 < radius_sq[i]
            if inside.any():
                scale = np.sqrt(radius_sq[i]) / np.maximum(dist[inside], 1e-12)
                Y[:, 1:-1][:, inside] = obs[i][:, inside] + rel[:, inside] * scale
        return Y


def _leap(
    fns: CondensedFunctions,
    solved: tuple[np.ndarray, np.ndarray],
    last: tuple[np.ndarray, np.ndarray] | None,
    grown: np.ndarray,
    true_sq: np.ndarray,
    v_next: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """A longer step along the secant of the last two rounds, if its point is in the
    domain: interior nodes (2(N-1),) and margins (m,) m^2; else None.

    A path pressed by its margin leaves little room, so growing the margin by that room
    takes many rounds (corridor-box's coarse starts: 2 mm a round); but the path moves
    out as the margin grows, so the last round's change, taken :data:`LEAPS` times,
    predicts it further out (a predictor-corrector continuation: the next round's Newton
    steps correct the prediction). ``solved`` and ``last`` are the last two rounds'
    (nodes, margins); ``grown`` the margins the room allows."""
    if last is None:
        return None
    P, margin_sq = solved
    d_path, d_margin = P - last[0], margin_sq - last[1]
    for times in LEAPS:
        margins = np.minimum(true_sq, margin_sq + times * d_margin)
        if not np.all(margins >= grown) or np.array_equal(margins, grown):
            continue  # no further than the room allows
        leap = P + times * d_path
        if _in_domain(fns, leap, margins, v_next):
            return leap, margins
    return None


def _in_domain(fns: CondensedFunctions, P: np.ndarray, margin_sq: np.ndarray, v: float) -> bool:
    """Whether interior nodes P (2(N-1),) have a finite cost with margins ``margin_sq``
    (m,) m^2 and velocity barrier ``v`` m/s, which are left in ``fns.par``."""
    fns.par[fns.margin_slots] = np.sqrt(margin_sq)
    fns.par[fns.v_max_slot] = v
    fns.trial[:] = P
    fns.eval_f()
    return bool(fns.out_f[1] > 0 and np.isfinite(fns.out_f[0]))


def _rounds(
    iterate: Callable,
    fns: CondensedFunctions,
    path: _Path,
    P: np.ndarray,
    margin_sq: np.ndarray,
    v_cur: float,
    budget: int,
    floor: float,
):
    """The continuation's rounds from margins ``margin_sq`` (m^2) and barrier ``v_cur``
    (m/s) to the true ones; restores them in ``fns.par``. Returns as :func:`enter_domain`."""
    data = path.data
    true_sq, v_true = data.margins**2, data.v_max
    total, last = 0, None
    for _ in range(MARGIN_ROUNDS):
        done = bool(np.all(margin_sq >= true_sq)) and v_cur <= v_true
        fns.par[fns.margin_slots] = np.sqrt(np.minimum(margin_sq, true_sq))
        fns.par[fns.v_max_slot] = v_cur
        P, status, converged, it = iterate(
            P, tolerance=None if done else 1.0, max_iter=budget - total
        )
        total += it
        if done or not converged or total >= budget:
            break
        Y = path.nodes(P)
        solved = (P, margin_sq)
        P, margin_sq = _grown(fns, path, Y, margin_sq, true_sq, v_cur, floor)
        v_next = max(v_true, v_cur - MARGIN_GROWTH * (v_cur - path.fastest(Y) / SIGMA_MAX))
        if v_next > v_true and v_next > (1 - MIN_SPEED_DROP) * v_cur:
            status = "the barrier continuation stalls"  # the path will not slow down
            break
        leap = _leap(fns, solved, last, margin_sq, true_sq, v_next)
        P, margin_sq = leap if leap is not None else (P, margin_sq)
        last, v_cur = solved, v_next
    fns.par[fns.margin_slots] = data.margins
    fns.par[fns.v_max_slot] = v_true
    if done or not converged or status.startswith("the barrier"):
        return P, status, converged and done, total
    return P, ("max_iter" if total >= budget else "continuation did not finish"), False, total
