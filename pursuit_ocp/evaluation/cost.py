"""Independent evaluation of the cost J of eq. (5) of a plan.

:func:`plan_cost` evaluates J from a plan's ``t, x, y`` arrays alone, by
exact integration of the velocity term and composite Gauss--Legendre
quadrature of the tracking and barrier terms against the scenario's true
target and obstacle laws. It shares no code with a solver: tests use it to
check a solver's reported cost.

Units are SI throughout: metres, seconds.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray
from ..scenario.config import Scenario, Weights

__all__ = ["plan_cost", "plan_cost_terms"]


def plan_cost_terms(
    t: npt.ArrayLike,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    scenario: Scenario,
    *,
    v_max: Optional[float] = None,
    weights: Optional[Weights] = None,
    obstacle_w_b: Optional[Sequence[float]] = None,
    gauss_points: int = 8,
    subintervals: int = 8,
) -> dict[str, Any]:
    """The terms of J (eq. 5) of a plan, evaluated independently of any solver.

    The plan is read as straight segments between its nodes travelled at
    constant speed ``v_k = |p[k+1] - p[k]| / (t[k+1] - t[k])``. The velocity
    term ``-w_v ln(v_max - v_k) dt_k`` is integrated exactly; the tracking
    term ``w_d |p - p_tar|^2`` and each barrier term
    ``-w_b,i ln(|p - p_obs,i|^2 - d_i^2)`` by composite Gauss--Legendre
    quadrature (``gauss_points`` nodes on each of ``subintervals`` equal
    pieces of every interval) against the ground-truth motion laws.

    Parameters
    ----------
    t, x, y : array_like, shape (n,)
        Node times (s, strictly increasing, absolute) and positions (m).
    scenario : Scenario
        Supplies target and obstacle laws, ``d_i = obstacles[i].margin`` and,
        unless overridden, ``v_max`` and the weights.
    v_max : float, optional
        Velocity barrier, m/s (default ``scenario.pursuer.v_max``).
    weights : Weights, optional
        Supplies ``w_d`` and ``w_v`` (default ``scenario.weights``). The
        barrier weights are the per-obstacle ``obstacles[i].w_b``.
    obstacle_w_b : sequence of float, optional
        Per-obstacle barrier weights overriding ``obstacles[i].w_b``.
    gauss_points, subintervals : int

    Returns
    -------
    dict
        ``{'velocity': float, 'tracking': float, 'barrier': {name: float},
        'total': float, 'feasible': bool, 'speeds': ndarray (n-1,)}``.
        ``total`` is +inf (and ``feasible`` False) when some ``v_k >= v_max``
        or some barrier argument is <= 0 at a node or quadrature point.
    """
    t, x, y, dt = _plan_nodes(t, x, y)
    v_max = float(scenario.pursuer.v_max if v_max is None else v_max)
    w = scenario.weights if weights is None else weights
    w_b = _barrier_weights(scenario, obstacle_w_b)

    speeds = np.hypot(np.diff(x), np.diff(y)) / dt
    out: dict[str, Any] = {
        "velocity": math.inf,
        "tracking": 0.0,
        "barrier": {},
        "total": math.inf,
        "feasible": False,
        "speeds": speeds,
    }

    tq, xq, yq, wt = _quadrature_points(t, x, y, int(gauss_points), int(subintervals))

    feasible = bool(np.all(speeds < v_max))
    if feasible:
        out["velocity"] = float(np.sum(-w.w_v * np.log(v_max - speeds) * dt))

    tar = scenario.target.motion.position(tq)
    out["tracking"] = float(w.w_d * np.sum(wt * ((xq - tar[:, 0]) ** 2 + (yq - tar[:, 1]) ** 2)))

    out["barrier"], outside_margins = _barrier_terms(scenario, w_b, (t, x, y), (tq, xq, yq, wt))
    feasible = feasible and outside_margins

    out["feasible"] = feasible
    if feasible:
        out["total"] = out["velocity"] + out["tracking"] + sum(out["barrier"].values())
    return out


def plan_cost(
    t: npt.ArrayLike,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    scenario: Scenario,
    *,
    v_max: Optional[float] = None,
    weights: Optional[Weights] = None,
    **kwargs: Any,
) -> float:
    """J of eq. (5) of a plan from its ``t, x, y`` arrays alone.

    J = integral over [t[0], t[-1]] of
    ``-w_v ln(v_max - v) - sum_i w_b,i ln(|p - p_obs,i|^2 - d_i^2) + w_d |p - p_tar|^2``.
    See :func:`plan_cost_terms` for the discretisation and the keyword
    arguments.

    Parameters
    ----------
    t, x, y : array_like, shape (n,)
        Node times, s, and positions, m.
    scenario : Scenario
    v_max : float, optional
        m/s; default ``scenario.pursuer.v_max``.
    weights : Weights, optional
        ``w_d``, ``w_v``; default ``scenario.weights``.

    Returns
    -------
    float
        J (dimensionless weights times seconds), or +inf when the plan
        reaches ``v >= v_max`` or enters an obstacle's margin.
    """
    total: float = plan_cost_terms(t, x, y, scenario, v_max=v_max, weights=weights, **kwargs)[
        "total"
    ]
    return total


def _plan_nodes(
    t: npt.ArrayLike, x: npt.ArrayLike, y: npt.ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The plan's node times and positions as float arrays, and the intervals ``dt`` (s).

    Raises
    ------
    ValueError
        Unless ``t, x, y`` are 1-D of equal length >= 2 and ``t`` is strictly increasing.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != x.shape or t.shape != y.shape or t.size < 2:
        raise ValueError("t, x, y must be 1-D arrays of equal length >= 2")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("t must be strictly increasing")
    return t, x, y, dt


def _barrier_weights(scenario: Scenario, obstacle_w_b: Optional[Sequence[float]]) -> list[float]:
    """The barrier weights w_b,i: ``obstacle_w_b`` if given, else ``obstacles[i].w_b``.

    Raises
    ------
    ValueError
        When ``obstacle_w_b`` has not one entry per obstacle.
    """
    w_b = (
        [o.w_b for o in scenario.obstacles]
        if obstacle_w_b is None
        else [float(b) for b in obstacle_w_b]
    )
    if len(w_b) != len(scenario.obstacles):
        raise ValueError("obstacle_w_b must have one entry per obstacle")
    return w_b


def _barrier_terms(
    scenario: Scenario,
    w_b: Sequence[float],
    nodes: tuple[FloatArray, FloatArray, FloatArray],
    quadrature: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> tuple[dict[str, float], bool]:
    """Each obstacle's barrier term ``-w_b,i ln(|p - p_obs,i|^2 - d_i^2)``, by name.

    Parameters
    ----------
    scenario : Scenario
        The obstacles' laws and margins.
    w_b : sequence of float
        The barrier weights, one per obstacle.
    nodes : tuple of ndarray
        ``(t, x, y)``, the plan's nodes.
    quadrature : tuple of ndarray
        ``(tq, xq, yq, wt)`` of :func:`_quadrature_points`.

    Returns
    -------
    terms : dict
        ``{name: float}``; +inf for an obstacle whose barrier argument is <= 0 at a
        node or quadrature point.
    outside : bool
        False when some term is +inf.
    """
    t, x, y = nodes
    tq, xq, yq, wt = quadrature
    terms: dict[str, float] = {}
    outside = True
    for obs, wb in zip(scenario.obstacles, w_b):
        q = obs.motion.position(tq)
        arg = (xq - q[:, 0]) ** 2 + (yq - q[:, 1]) ** 2 - obs.margin**2
        qn = obs.motion.position(t)
        arg_nodes = (x - qn[:, 0]) ** 2 + (y - qn[:, 1]) ** 2 - obs.margin**2
        if np.any(arg <= 0) or np.any(arg_nodes <= 0):
            outside = False
            terms[obs.name] = math.inf
        else:
            terms[obs.name] = float(-wb * np.sum(wt * np.log(arg)))
    return terms, outside


def _quadrature_points(
    t: FloatArray, x: FloatArray, y: FloatArray, gauss_points: int, subintervals: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Composite Gauss--Legendre points of the plan's straight segments.

    Returns ``(tq, xq, yq, wt)``, each of shape ``((n-1) * subintervals *
    gauss_points,)``: times (s), positions (m) and weights (s, summing to
    ``t[-1] - t[0]``), ordered by interval k, piece j, node q.
    """
    dt = np.diff(t)
    xi, wq = np.polynomial.legendre.leggauss(gauss_points)
    m = subintervals
    frac = ((np.arange(m)[:, None] + 0.5 * (xi[None, :] + 1.0)) / m).ravel()  # (m*Q,) in (0,1)
    wfrac = np.tile(0.5 * wq / m, m)  # sums to 1
    tq = (t[:-1, None] + dt[:, None] * frac[None, :]).ravel()
    xq = (x[:-1, None] + np.diff(x)[:, None] * frac[None, :]).ravel()
    yq = (y[:-1, None] + np.diff(y)[:, None] * frac[None, :]).ravel()
    wt = (dt[:, None] * wfrac[None, :]).ravel()  # dt weights
    return tq, xq, yq, wt
