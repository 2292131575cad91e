"""Trajectories and solver results: what a solver hands back.

A :class:`Trajectory` is the pursuer's path as time-stamped samples; a
:class:`PlanResult` wraps one with the solver's outcome. Non-convergence is
data (``success=False`` with ``status`` and ``message``), not an exception.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import numpy.typing as npt

__all__ = ["FloatArray", "Trajectory", "SolverStats", "PlanResult"]

#: A float64 array: the type of every numeric array this package hands out
#: (trajectory samples, costates, metric series). Import it from here.
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Trajectory:
    """Pursuer samples on a strictly increasing time grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time, s.
    x, y : ndarray, shape (n,)
        Position, m.
    v : ndarray, shape (n,)
        Speed, m/s. For a plan with piecewise-constant controls ``v[k]`` is
        the speed on ``[t[k], t[k+1])`` and the last entry repeats it.
    theta : ndarray, shape (n,)
        Heading, rad (same convention as ``v``).
    piecewise_constant_controls : bool
        True when ``v`` and ``theta`` hold between samples (a plan); False
        when they are instantaneous samples read as a polyline (a robot log).
    """

    t: FloatArray
    x: FloatArray
    y: FloatArray
    v: FloatArray
    theta: FloatArray
    piecewise_constant_controls: bool = False

    def __post_init__(self) -> None:
        n = np.shape(self.t)[0]
        for name in ("t", "x", "y", "v", "theta"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"Trajectory.{name} has shape {arr.shape}, expected ({n},)")
            object.__setattr__(self, name, arr)
        if n < 2 or np.any(np.diff(self.t) <= 0):
            raise ValueError("Trajectory.t must hold at least 2 strictly increasing times")

    @property
    def positions(self) -> FloatArray:
        """Positions, shape (n, 2), m."""
        return np.column_stack([self.x, self.y])

    def sample(self, t: npt.ArrayLike) -> dict[str, FloatArray]:
        """State and control at arbitrary times within ``[t[0], t[-1]]``.

        Positions are interpolated linearly (exact for a plan, whose
        controls are constant on each interval); controls are held on each
        interval for a plan and interpolated linearly otherwise. Times
        outside the grid are clamped to its ends.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Query times, s.

        Returns
        -------
        dict
            ``{'t', 'x', 'y', 'v', 'theta'}``, each of shape (m,) (scalars
            for a scalar ``t``).
        """
        tq = np.clip(np.asarray(t, dtype=float), self.t[0], self.t[-1])
        out = {"t": tq, "x": np.interp(tq, self.t, self.x), "y": np.interp(tq, self.t, self.y)}
        if self.piecewise_constant_controls:
            k = np.clip(np.searchsorted(self.t, tq, side="right") - 1, 0, len(self.t) - 2)
            out["v"] = self.v[k]
            out["theta"] = self.theta[k]
        else:
            out["v"] = np.interp(tq, self.t, self.v)
            out["theta"] = np.interp(tq, self.t, np.unwrap(self.theta))
        return out


@dataclass(frozen=True)
class SolverStats:
    """What the solver reports about one plan.

    ``solve_time_s`` is the wall time of the solve calls (all starts of a
    multi-start search); ``build_time_s`` the time spent constructing the
    solver for this call (0 when a built one was reused).
    """

    name: str
    status: str
    iterations: int
    solve_time_s: float
    build_time_s: float
    n_starts: int = 1
    n_local_optima: int = 1
    local_optima_costs: tuple[float, ...] = ()


@dataclass(frozen=True)
class PlanResult:
    """A planned trajectory and how it was obtained.

    Attributes
    ----------
    success : bool
        True when the solver converged to a plan that keeps every margin.
    status, message : str
        Solver status word and a human-readable explanation.
    method : str
        'direct' or 'indirect'.
    trajectory : Trajectory or None
        The plan (None when no plan could be produced at all).
    cost : float
        J of eq. (5) as evaluated by the solver's own discretisation.
    stats : SolverStats
    costates : ndarray, shape (n, 2), optional
        Costates λ1, λ2 on the trajectory's grid, when the method has them.

    Method-specific data are typed fields of subclasses:
    :class:`~pursuit_ocp.solvers.base.DirectPlan`,
    :class:`~pursuit_ocp.solvers.bvp.IndirectPlan`,
    :class:`~pursuit_ocp.planning.baselines.reactive.ReactivePlan` and
    :class:`~pursuit_ocp.planning.baselines.icqo.ICQOPlan`.
    """

    success: bool
    status: str
    message: str
    method: str
    trajectory: Optional[Trajectory]
    cost: float
    stats: SolverStats
    costates: Optional[FloatArray] = None

    def sample(self, t: npt.ArrayLike) -> dict[str, FloatArray]:
        """Sample the plan; see :meth:`Trajectory.sample`."""
        if self.trajectory is None:
            raise ValueError(f"no trajectory to sample: the solve ended with {self.status!r}")
        return self.trajectory.sample(t)
