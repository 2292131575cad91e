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

__all__ = [
    "PursuitProblem",
    "ProblemData",
    "TurnLimit",
    "TURN_RELAXATION",
    "problem_from_scenario",
    "turn_limit_of",
]

#: A trajectory ``t (n,) -> positions (n, 2)``, m; e.g. ``MotionLaw.position``.
TrajectoryFn = Callable[[FloatArray], FloatArray]

#: A CasADi symbolic expression: all arguments of a call are SX, or all are MX.
_Sym = TypeVar("_Sym", ca.SX, ca.MX)

#: δ of the turn barrier: ``-log z`` above it, its quadratic C2 extension below
#: (a relaxed log barrier), so the term is finite from any guess.
TURN_RELAXATION = 0.01


def _turn_functions() -> tuple[ca.Function, ca.Function]:
    """``room(u_prev, u_next, lim) -> z`` and the relaxed barrier ``beta(z)``.

    ``lim = (omega_max h, a_max h)`` (m/s per interval, times rad for the first). The
    velocity change ``du = u_next - u_prev`` of two consecutive intervals must lie in
    the ellipse with semi-axis ``a h`` along the mean velocity ``ub`` and
    ``rho = sqrt((omega h)^2 |ub|^2 + (a h)^2)`` across it:
    ``r = (|du|^2 + (omega / a)^2 (du . ub)^2) / rho^2 <= 1``, and ``z = 1 - r``.
    Along the motion this is exactly ``|dv| <= a h`` (at any speed); across it, a
    heading change ``|dtheta| <= omega h sqrt(1 + (a / (omega v))^2)``, i.e. the turn
    rate limit once ``v >> a / omega``. Smooth everywhere (``rho >= a h > 0``),
    standstill included, and ``r = 0`` on a straight line at constant speed.
    """
    u_prev, u_next, lim = ca.SX.sym("u_prev", 2), ca.SX.sym("u_next", 2), ca.SX.sym("lim", 2)
    du, ub = u_next - u_prev, 0.5 * (u_next + u_prev)
    turn, acc = lim[0], lim[1]
    rho2 = turn * turn * ca.dot(ub, ub) + acc * acc
    r = (ca.dot(du, du) + (turn / acc) ** 2 * ca.dot(du, ub) ** 2) / rho2
    room = ca.Function(
        "turn_room", [u_prev, u_next, lim], [1 - r], ["u_prev", "u_next", "lim"], ["z"]
    )
    z, dlt = ca.SX.sym("z"), TURN_RELAXATION
    quad = 0.5 * ((z - 2 * dlt) / dlt) ** 2 - 0.5 - np.log(dlt)
    beta = ca.if_else(z > dlt, -ca.log(ca.fmax(z, dlt)), quad)
    return room, ca.Function("relaxed_log", [z], [beta], ["z"], ["beta"])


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
    turn_room, relaxed_log : casadi.Function
        The turn-rate and acceleration limit of consecutive intervals (see
        :meth:`turn_cost`): ``(u_prev, u_next, (omega h, a h)) -> z`` (the limit is
        ``z >= 0``) and the relaxed barrier ``z -> beta(z)`` (:data:`TURN_RELAXATION`).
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
        self.turn_room, self.relaxed_log = _turn_functions()

    def turn_cost(self, V: _Sym, turn: _Sym, h: _Sym) -> _Sym:
        """The turn term ``w h sum_k beta(z_k)``, symbolically (both transcriptions use it).

        Parameters
        ----------
        V : casadi SX or MX, shape (2, N)
            Velocity vectors of the intervals (constant on each), m/s.
        turn : casadi SX or MX, shape (6,)
            :meth:`ProblemData.turn_parameters`: ``(omega_max rad/s, a_max m/s^2,
            w, first, u0 (2,) m/s)``; ``first`` is 1 when the robot's velocity ``u0``
            at the start counts as the interval before the first, else 0.
        h : casadi SX or MX
            Interval length, s.

        Returns
        -------
        Scalar, cost units. Zero on a straight path at constant speed (with ``first``,
        one continuing ``u0``).
        """
        N = V.shape[1]
        prev = ca.horzcat(turn[4:6], V[:, :-1])
        lim = ca.repmat(ca.vertcat(turn[0] * h, turn[1] * h), 1, N)
        beta = self.relaxed_log.map(N)(self.turn_room.map(N)(prev, V, lim))
        counted = ca.horzcat(turn[3], ca.DM.ones(1, N - 1))
        return turn[2] * h * ca.dot(counted, beta)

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
class TurnLimit:
    """The robot's limits the turn term of :meth:`PursuitProblem.turn_cost` keeps a plan in.

    Attributes
    ----------
    rate : float
        Turn-rate limit omega_max, rad/s (> 0).
    acceleration : float
        Acceleration limit a_max, m/s^2 (> 0).
    weight : float
        w of the barrier term (>= 0), cost units per s.
    """

    rate: float
    acceleration: float
    weight: float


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
    turn : TurnLimit or None
        The robot's turn-rate and acceleration limit as a cost term of the direct
        method (``solver.turn_rate``); None: no such term (the paper's J).
    start_velocity : ndarray, shape (2,), or None
        The robot's velocity vector at ``t0``, m/s: with ``turn``, the first interval
        is limited against it too; None: no first term.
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
    turn: Optional[TurnLimit] = None
    start_velocity: Optional[FloatArray] = None

    def turn_parameters(self) -> FloatArray:
        """The ``turn`` vector of :meth:`PursuitProblem.turn_cost`, shape (6,);
        without :attr:`turn`, limits of 1 and weight 0 (the term vanishes)."""
        t = self.turn if self.turn is not None else TurnLimit(1.0, 1.0, 0.0)
        u0 = np.zeros(2) if self.start_velocity is None else np.asarray(self.start_velocity)
        first = 0.0 if self.start_velocity is None else 1.0
        return np.array([t.rate, t.acceleration, t.weight, first, u0[0], u0[1]], dtype=float)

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
        turn=turn_limit_of(scenario, closed_loop=False),
    )


def turn_limit_of(scenario: Scenario, *, closed_loop: bool) -> Optional[TurnLimit]:
    """``solver.turn_rate`` resolved: None when off, else the limits the plans respect.

    ``auto`` is on in closed loop only (the robot's ``max_turn_rate``), so open-loop
    plans keep the paper's J; a number (rad/s) is on in both. The acceleration limit
    is the robot's ``max_acceleration``, the weight ``solver.turn_weight``.
    """
    setting, robot = scenario.solver.turn_rate, scenario.robot
    if setting == "off" or (setting == "auto" and not closed_loop):
        return None
    rate = robot.max_turn_rate if setting == "auto" else float(setting)
    return TurnLimit(rate, float(robot.max_acceleration), float(scenario.solver.turn_weight))
