"""The optimal control problem of eq. (5), written once.

:class:`PursuitProblem` holds the symbolic pieces — unicycle dynamics, the
running cost with its three terms, the margin functions and the terminal
interception constraint — as CasADi functions. The direct transcription
discretises them and the indirect method differentiates them (its Hamiltonian
is built here from the same pieces), so neither solver retypes the model.

:class:`ProblemData` is one numeric instance: where the pursuer starts, the
horizon, and the (true or predicted) trajectories of target and obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, TypeVar

import casadi as ca
import numpy as np
import numpy.typing as npt

from ..scenario.config import Scenario
from .solution import FloatArray

__all__ = ["PursuitProblem", "ProblemData", "problem_from_scenario"]

#: A trajectory ``t (n,) -> positions (n, 2)``, m; e.g. ``MotionLaw.position``.
TrajectoryFn = Callable[[FloatArray], FloatArray]

#: A CasADi symbolic expression: all arguments of a call are SX, or all are MX.
_Sym = TypeVar("_Sym", ca.SX, ca.MX)


class PursuitProblem:
    """Symbolic eq. (5) for ``n_obstacles`` obstacles.

    Conventions: state ``p = (x, y)`` (m); control ``u = (v, theta)`` (m/s,
    rad); weights vector ``w = (w_d, w_v, v_max, w_b_1, ..., w_b_m)``;
    margins ``d`` (m, shape (m,)); obstacle positions ``P_obs`` (2, m).

    Attributes
    ----------
    dynamics : casadi.Function
        ``(p, u) -> p_dot``, shape (2,).
    margins : casadi.Function
        ``(p, P_obs, d) -> g``, ``g_i = |p - p_obs,i|^2 - d_i^2`` (m^2), shape (m,).
    stage_cost_lifted : casadi.Function
        ``(p, u, p_tar, s, w) -> L``: the integrand with the obstacle barriers
        written on ``s`` (the margin values, lifted to variables by the direct
        method so the logarithm is only ever evaluated where ``s > 0``).
    cost_terms : casadi.Function
        ``(p, u, p_tar, s, w) -> (velocity, obstacle, tracking)``, the three
        terms of the integrand.
    running_cost : casadi.Function
        ``(p, u, p_tar, P_obs, d, w) -> L`` with ``s = g(p)``.
    terminal : casadi.Function
        ``(p, p_tar) -> p - p_tar``, the interception constraint eq. (2).
    hamiltonian : casadi.Function
        ``(p, lam, u, p_tar, P_obs, d, w) -> H = L + lam . f`` (the minimum
        principle's convention; the paper's eq. (7) is ``-H``).
    """

    def __init__(self, n_obstacles: int) -> None:
        if not isinstance(n_obstacles, int) or n_obstacles < 0:
            raise ValueError(f"n_obstacles must be a non-negative int, got {n_obstacles!r}")
        m = self.n_obstacles = n_obstacles
        p = ca.SX.sym("p", 2)
        u = ca.SX.sym("u", 2)
        lam = ca.SX.sym("lam", 2)
        p_tar = ca.SX.sym("p_tar", 2)
        p_obs = ca.SX.sym("P_obs", 2, m)
        d = ca.SX.sym("d", m)
        s = ca.SX.sym("s", m)
        w = ca.SX.sym("w", 3 + m)
        w_d, w_v, v_max, w_b = w[0], w[1], w[2], w[3:]
        v, theta = u[0], u[1]

        f = ca.vertcat(v * ca.cos(theta), v * ca.sin(theta))
        rel = ca.repmat(p, 1, m) - p_obs
        g = (ca.sum1(rel * rel) if m else ca.SX(1, 0)).T - d * d

        velocity_term = -w_v * ca.log(v_max - v)
        obstacle_term = -ca.dot(w_b, ca.log(s)) if m else ca.SX(0)
        err = p - p_tar
        tracking_term = w_d * ca.dot(err, err)
        stage = velocity_term + obstacle_term + tracking_term

        self.dynamics = ca.Function("f", [p, u], [f], ["p", "u"], ["p_dot"])
        self.margins = ca.Function("g", [p, p_obs, d], [g], ["p", "P_obs", "d"], ["g"])
        self.stage_cost_lifted = ca.Function(
            "L_lifted", [p, u, p_tar, s, w], [stage], ["p", "u", "p_tar", "s", "w"], ["L"]
        )
        self.cost_terms = ca.Function(
            "L_terms",
            [p, u, p_tar, s, w],
            [velocity_term, obstacle_term, tracking_term],
            ["p", "u", "p_tar", "s", "w"],
            ["velocity", "obstacle", "tracking"],
        )
        running = self.stage_cost_lifted(p, u, p_tar, self.margins(p, p_obs, d), w)
        self.running_cost = ca.Function(
            "L",
            [p, u, p_tar, p_obs, d, w],
            [running],
            ["p", "u", "p_tar", "P_obs", "d", "w"],
            ["L"],
        )
        self.terminal = ca.Function("psi", [p, p_tar], [p - p_tar], ["p", "p_tar"], ["psi"])
        self.hamiltonian = ca.Function(
            "H",
            [p, lam, u, p_tar, p_obs, d, w],
            [running + ca.dot(lam, f)],
            ["p", "lam", "u", "p_tar", "P_obs", "d", "w"],
            ["H"],
        )

    def margins_along(self, P: _Sym, obstacle_rows: _Sym, d: _Sym) -> _Sym:
        """Margins ``g`` at a sequence of positions, symbolically (transcriptions use this).

        Parameters
        ----------
        P : casadi SX or MX, shape (2, n)
            Positions, m.
        obstacle_rows : casadi SX or MX, shape (2m, n)
            Obstacle i's position at rows 2i, 2i+1, one column per position, m.
        d : casadi SX or MX, shape (m,)
            Margins, m.

        Returns
        -------
        shape (m, n), m^2.
        """
        n, m = P.shape[1], self.n_obstacles
        return self.margins.map(n)(P, ca.reshape(obstacle_rows, 2, m * n), ca.repmat(d, 1, n))


@dataclass(frozen=True)
class ProblemData:
    """One numeric instance of the problem, on ``[t0, t_final]``.

    Attributes
    ----------
    start : ndarray, shape (2,)
        Pursuer position at ``t0``, m.
    t0, t_final : float
        Horizon, s; ``t_final`` is T_int.
    target : callable
        ``t (n,) -> (n, 2)`` target positions (true law or prediction), m.
    obstacles : tuple of callables
        Same, one per obstacle.
    margins : ndarray, shape (m,)
        d_i, m.
    w_b : ndarray, shape (m,)
        Per-obstacle steering weights.
    w_d, w_v, v_max : float
        Tracking weight, velocity-barrier weight, velocity barrier (m/s).
    names : tuple of str
        Obstacle names, for messages.
    """

    start: FloatArray
    t0: float
    t_final: float
    target: TrajectoryFn
    obstacles: tuple[TrajectoryFn, ...]
    margins: FloatArray
    w_b: FloatArray
    w_d: float
    w_v: float
    v_max: float
    names: tuple[str, ...] = ()

    @property
    def n_obstacles(self) -> int:
        """m, the number of obstacles."""
        return len(self.obstacles)

    @property
    def weights(self) -> FloatArray:
        """``(w_d, w_v, v_max, w_b_1..m)``, the ``w`` of :class:`PursuitProblem`."""
        return np.concatenate([[self.w_d, self.w_v, self.v_max], self.w_b])

    def target_end(self) -> FloatArray:
        """Target position at ``t_final``, shape (2,), m."""
        end: FloatArray = np.asarray(self.target(np.array([self.t_final])))[0]
        return end

    def obstacle_positions(self, t: npt.ArrayLike) -> FloatArray:
        """Obstacle positions at times ``t`` (n,), shape (m, n, 2), m."""
        t = np.asarray(t, dtype=float)
        if not self.obstacles:
            return np.zeros((0, t.size, 2))
        return np.stack([np.asarray(fn(t)) for fn in self.obstacles])


def problem_from_scenario(
    scenario: Scenario,
    *,
    t0: float = 0.0,
    start: Optional[npt.ArrayLike] = None,
    v_max: Optional[float] = None,
) -> ProblemData:
    """The open-loop problem of a scenario: the true laws of target and obstacles.

    Parameters
    ----------
    scenario : Scenario
    t0 : float, optional
        Start of the horizon, s (default 0).
    start : array_like, shape (2,), optional
        Pursuer position at ``t0`` (default: the scenario's start), m.
    v_max : float, optional
        Override of the velocity barrier, m/s.
    """
    obs = scenario.obstacles
    return ProblemData(
        start=np.asarray(scenario.pursuer.start if start is None else start, dtype=float),
        t0=float(t0),
        t_final=float(scenario.mission.t_int),
        target=scenario.target.motion.position,
        obstacles=tuple(o.motion.position for o in obs),
        margins=np.array([o.margin for o in obs], dtype=float),
        w_b=np.array([o.w_b for o in obs], dtype=float),
        w_d=float(scenario.weights.w_d),
        w_v=float(scenario.weights.w_v),
        v_max=float(scenario.pursuer.v_max if v_max is None else v_max),
        names=tuple(o.name for o in obs),
    )
