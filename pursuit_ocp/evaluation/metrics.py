"""Evaluation of trajectories against the ground truth (contract section 3).

:func:`compute_metrics` gives the contract's ``metrics`` object (rmste, ce,
pv, msm, margin_violations, final_miss, intercepted, t_intercept) of a
pursuer :class:`~pursuit_ocp.model.solution.Trajectory`, read as a polyline
and resampled densely, against the scenario's true target and obstacle laws.
It shares no code with a solver (nor does the other independent evaluation,
:func:`pursuit_ocp.evaluation.cost.plan_cost`).

Units are SI throughout: metres, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping, Optional

import numpy as np
import numpy.typing as npt
from scipy.optimize import minimize_scalar

from ..scenario.config import Scenario
from ..model.solution import FloatArray, Trajectory
from ..scenario.motion import MotionLaw
from .clearance import shape_clearance

__all__ = [
    "Metrics",
    "compute_metrics",
    "dense_time_grid",
    "DEFAULT_SAMPLES_PER_INTERVAL",
    "DEFAULT_DENSE_DT",
    "MAX_DENSE_POINTS",
]

#: Default minimum number of dense sub-steps in every trajectory interval.
DEFAULT_SAMPLES_PER_INTERVAL = 20
#: Default maximum dense step, s.
DEFAULT_DENSE_DT = 0.005
#: Cap on the number of points of the dense grid.
MAX_DENSE_POINTS = 200_000
#: How many of the smallest local minima of each obstacle distance are refined.
_MAX_REFINED_MINIMA = 32


def _frozen_map(m: Mapping[str, float]) -> Mapping[str, float]:
    return MappingProxyType(dict(m))


@dataclass(frozen=True)
class Metrics:
    """The contract's metrics of one trajectory (contract section 3).

    Attributes
    ----------
    rmste : float
        Root-mean-square tracking error ``sqrt(mean_t |p - p_tar|^2)``, m.
    ce : float
        Control effort ``integral v^2 dt``, m^2/s.
    pv : float
        Peak velocity ``max v``, m/s.
    msm : Mapping[str, float]
        Obstacle name -> minimum centre distance over the trajectory, m
        (read-only mapping, in the scenario's obstacle order).
    margin_violations : tuple of str
        Names whose ``msm`` is strictly below their margin.
    final_miss : float
        ``|p(t_end) - p_tar(t_end)|``, m.
    intercepted : bool
        ``final_miss <= mission.intercept_radius``.
    t_intercept : float or None
        The time of the trajectory's last sample when intercepted, else None, s.
    closest_approach : Mapping[str, float]
        Obstacle name -> time at which ``msm`` is attained, s (not part of
        the JSON contract; used by plotting).
    t_start, t_end : float
        The trajectory's time span, s (not part of the JSON contract).
    shape_clearance : Mapping[str, float]
        Shaped obstacle name -> least gap between the pursuer's body (a disc of
        ``pursuer.radius``) and the obstacle's true shape, m
        (:func:`~pursuit_ocp.evaluation.clearance.shape_clearance`); empty
        without shaped obstacles (and then not in the JSON).
    """

    rmste: float
    ce: float
    pv: float
    msm: Mapping[str, float] = field(default_factory=dict, hash=False)
    margin_violations: tuple[str, ...] = ()
    final_miss: float = 0.0
    intercepted: bool = False
    t_intercept: Optional[float] = None
    closest_approach: Mapping[str, float] = field(default_factory=dict, hash=False)
    t_start: float = 0.0
    t_end: float = 0.0
    shape_clearance: Mapping[str, float] = field(default_factory=dict, hash=False)
    tracking_deviation_rms: Optional[float] = None
    tracking_deviation_max: Optional[float] = None
    turn_saturation_share: Optional[float] = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "msm", _frozen_map({str(k): float(v) for k, v in self.msm.items()})
        )
        object.__setattr__(
            self,
            "closest_approach",
            _frozen_map({str(k): float(v) for k, v in self.closest_approach.items()}),
        )
        object.__setattr__(self, "margin_violations", tuple(str(n) for n in self.margin_violations))
        object.__setattr__(
            self,
            "shape_clearance",
            _frozen_map({str(k): float(v) for k, v in self.shape_clearance.items()}),
        )

    @property
    def msm_dict(self) -> dict[str, float]:
        """A plain (mutable) copy of :attr:`msm`."""
        return dict(self.msm)

    def to_dict(self) -> dict[str, Any]:
        """The contract's ``metrics`` JSON object.

        Returns
        -------
        dict
            Exactly the keys ``rmste, ce, pv, msm, margin_violations,
            final_miss, intercepted, t_intercept`` with plain Python
            floats, a dict, a list, a bool and a float or None; and
            ``shape_clearance`` (a dict) when a shaped obstacle exists; closed loop,
            ``tracking_deviation_rms``, ``tracking_deviation_max`` and
            ``turn_saturation_share`` (floats, NaN when no plan was adopted).
        """
        out: dict[str, Any] = {
            "rmste": float(self.rmste),
            "ce": float(self.ce),
            "pv": float(self.pv),
            "msm": {k: float(v) for k, v in self.msm.items()},
            "margin_violations": list(self.margin_violations),
            "final_miss": float(self.final_miss),
            "intercepted": bool(self.intercepted),
            "t_intercept": None if self.t_intercept is None else float(self.t_intercept),
        }
        if self.shape_clearance:
            out["shape_clearance"] = {k: float(v) for k, v in self.shape_clearance.items()}
        for key in ("tracking_deviation_rms", "tracking_deviation_max", "turn_saturation_share"):
            if getattr(self, key) is not None:
                out[key] = float(getattr(self, key))
        return out


# ---------------------------------------------------------------------------
# dense resampling


def dense_time_grid(
    t: npt.ArrayLike,
    *,
    samples_per_interval: Optional[int] = None,
    dense_dt: Optional[float] = None,
    max_points: int = MAX_DENSE_POINTS,
) -> FloatArray:
    """A dense time grid that contains every original sample time.

    Interval ``[t[k], t[k+1]]`` is split into ``m_k`` equal steps with
    ``m_k = max(samples_per_interval, ceil((t[k+1] - t[k]) / dense_dt))``
    (the finer of the two rules). With both arguments None the defaults
    :data:`DEFAULT_SAMPLES_PER_INTERVAL` and :data:`DEFAULT_DENSE_DT` apply;
    with one given only that rule applies. If the grid would exceed
    ``max_points`` the counts are scaled down (each interval keeps >= 1 step).

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times, s.
    samples_per_interval : int, optional
    dense_dt : float, optional
        Maximum dense step, s.
    max_points : int

    Returns
    -------
    ndarray, shape (M,)
        Strictly increasing times, s, with ``t`` as a subset.
    """
    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    if samples_per_interval is None and dense_dt is None:
        samples_per_interval, dense_dt = DEFAULT_SAMPLES_PER_INTERVAL, DEFAULT_DENSE_DT
    sub = np.ones(dt.shape, dtype=np.int64)
    if samples_per_interval is not None:
        sub = np.maximum(sub, int(samples_per_interval))
    if dense_dt is not None:
        if not dense_dt > 0:
            raise ValueError(f"dense_dt must be > 0, got {dense_dt}")
        sub = np.maximum(sub, np.ceil(dt / dense_dt - 1e-9).astype(np.int64))
    total = int(sub.sum())
    if total + 1 > max_points:
        sub = np.maximum(1, np.floor(sub * (max_points - 1) / total).astype(np.int64))
        total = int(sub.sum())
    first = np.concatenate([[0], np.cumsum(sub)[:-1]])
    local = np.arange(total) - np.repeat(first, sub)
    grid = np.repeat(t[:-1], sub) + np.repeat(dt, sub) * local / np.repeat(sub, sub)
    return np.append(grid, t[-1])


def _trapezoid(y: FloatArray, x: FloatArray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def _control_effort(traj: Trajectory) -> float:
    """``integral v^2 dt`` under the trajectory's control semantics, m^2/s."""
    dt = np.diff(traj.t)
    if traj.piecewise_constant_controls:
        vk = traj.v[:-1]
        return float(np.sum(vk * vk * dt))
    # v linear between samples a -> b: integral of v^2 is dt (a^2 + ab + b^2) / 3 exactly.
    a, b = traj.v[:-1], traj.v[1:]
    return float(np.sum(dt * (a * a + a * b + b * b) / 3.0))


def _min_distance(
    traj: Trajectory, motion: MotionLaw, grid: FloatArray, p_dense: FloatArray
) -> tuple[float, float]:
    """Minimum centre distance between the pursuer polyline and ``motion``.

    Returns ``(d_min, t_min)``. The dense grid gives candidates; the smallest
    local minima are refined by a bounded scalar minimisation on their
    bracketing dense interval.
    """
    d = np.linalg.norm(p_dense - motion.position(grid), axis=1)
    i_best = int(np.argmin(d))
    best_d, best_t = float(d[i_best]), float(grid[i_best])
    if d.size < 3:
        return best_d, best_t
    interior = np.arange(1, d.size - 1)
    is_min = (d[1:-1] < d[:-2]) & (d[1:-1] <= d[2:])
    cand = interior[is_min]
    if cand.size > _MAX_REFINED_MINIMA:
        cand = cand[np.argsort(d[cand])[:_MAX_REFINED_MINIMA]]
    tt, xx, yy = traj.t, traj.x, traj.y

    def dist(s: float) -> float:
        q = motion.position(np.array([s]))[0]
        return math.hypot(np.interp(s, tt, xx) - q[0], np.interp(s, tt, yy) - q[1])

    for i in cand:
        lo, hi = float(grid[i - 1]), float(grid[i + 1])
        res = minimize_scalar(
            dist, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12, "maxiter": 500}
        )
        if res.fun < best_d:
            best_d, best_t = float(res.fun), float(res.x)
    return best_d, best_t


def compute_metrics(
    trajectory: Trajectory,
    scenario: Scenario,
    *,
    samples_per_interval: Optional[int] = None,
    dense_dt: Optional[float] = None,
) -> Metrics:
    """Contract metrics of a pursuer trajectory against the ground truth.

    The pursuer is read as a polyline in ``(t, x, y)``; target and
    obstacles are evaluated from their true motion laws
    (``scenario.target.motion``, ``scenario.obstacles[i].motion``) at
    absolute times. Both are compared on a dense grid
    (:func:`dense_time_grid`) that contains every sample time.

    Parameters
    ----------
    trajectory : Trajectory
        Samples ``t, x, y, v`` of shape (n,): s, m, m, m/s.
    scenario : Scenario
    samples_per_interval : int, optional
        Minimum dense steps per trajectory interval (default 20).
    dense_dt : float, optional
        Maximum dense step, s (default 0.005).

    Returns
    -------
    Metrics
        ``rmste`` (m) is ``sqrt`` of the trapezoidal time-average of
        ``|p - p_tar|^2`` on the dense grid; ``ce`` (m^2/s) is the exact
        integral of ``v^2`` under :meth:`Trajectory.sample`'s semantics
        (held on each interval for a plan, linear otherwise); ``pv`` (m/s)
        the maximum of the ``v`` samples; ``msm[name]`` (m) the minimum
        centre distance, refined between dense points to ~1e-9 s by
        bounded scalar minimisation; ``margin_violations`` the names with
        ``msm < margin``; ``final_miss`` (m) the distance at the last
        sample; ``intercepted`` whether ``final_miss <= intercept_radius``;
        ``t_intercept`` (s) the last sample time when intercepted, else None;
        ``shape_clearance[name]`` (m) for each shaped obstacle.
    """
    traj = trajectory
    grid = dense_time_grid(traj.t, samples_per_interval=samples_per_interval, dense_dt=dense_dt)
    p = np.column_stack([np.interp(grid, traj.t, traj.x), np.interp(grid, traj.t, traj.y)])
    duration = float(traj.t[-1] - traj.t[0])

    err2 = np.sum((p - scenario.target.motion.position(grid)) ** 2, axis=1)
    rmste = math.sqrt(max(_trapezoid(err2, grid) / duration, 0.0))

    ce = _control_effort(traj)
    pv = float(np.max(traj.v))

    msm, t_ca, violations, clear = {}, {}, [], {}
    for obs in scenario.obstacles:
        dmin, tmin = _min_distance(traj, obs.motion, grid, p)
        msm[obs.name], t_ca[obs.name] = dmin, tmin
        if dmin < obs.margin:
            violations.append(obs.name)
        if obs.shape is not None:
            clear[obs.name] = shape_clearance(traj, obs, scenario.pursuer.radius, grid, p)[0]

    t_end = float(traj.t[-1])
    p_end = np.array([traj.x[-1], traj.y[-1]])
    p_tar_end = scenario.target.motion.position(np.array([t_end]))[0]
    final_miss = float(np.linalg.norm(p_end - p_tar_end))
    intercepted = bool(final_miss <= scenario.mission.intercept_radius)
    return Metrics(
        rmste=rmste,
        ce=ce,
        pv=pv,
        msm=msm,
        margin_violations=tuple(violations),
        final_miss=final_miss,
        intercepted=intercepted,
        t_intercept=t_end if intercepted else None,
        closest_approach=t_ca,
        t_start=float(traj.t[0]),
        t_end=t_end,
        shape_clearance=clear,
    )
