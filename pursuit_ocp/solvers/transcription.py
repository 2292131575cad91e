"""Direct method: the OCP transcribed with CasADi's Opti stack.

Transcription. Controls ``(v, theta)`` are constant on each of N equal
intervals, so the unicycle's motion over an interval is exactly a straight
segment, ``p_{k+1} = p_k + h v_k (cos theta_k, sin theta_k)``. The running cost
is integrated by the midpoint rule (second order). The obstacle barriers are
written on lifted variables ``s_k = g(p_mid,k) >= eps`` and the speed as
``v = v_max * sigma`` with ``0 <= sigma <=``
:data:`~pursuit_ocp.solvers.base.SIGMA_MAX`: both are simple bounds,
which interior-point and SQP solvers keep satisfied at every iterate, so the
logarithms are defined from any initial guess (a straight line through an
obstacle included) and no relaxed phase is needed. Explicit margin
constraints ``g >= eps`` also hold at every node.

Layout. Variables and constraints are created stage by stage (x_0, u_0,
x_1, u_1, ...; each stage's dynamics gap, then its path constraints), where
stage k's control is ``(sigma_k, theta_k, s_k)``. IPOPT does not care; fatrop's
structure detection needs exactly this.

The NLP is built once per (m obstacles, N, solver) with everything that
changes between solves as parameters — start, step, weights, v_max, margins
and the sampled target/obstacle trajectories — and cached
(:func:`~pursuit_ocp.solvers.backends.get_transcription`), so replans and weight
sweeps re-solve without rebuilding.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable

import casadi as ca
import numpy as np
import numpy.typing as npt

from ..errors import SolverError
from ..model.problem import ProblemData, PursuitProblem
from .base import SIGMA_MAX, RawSolution, reference_samples
from .ipopt_stop import StopCallback

__all__ = ["DirectTranscription", "SOLVERS"]

#: Solver back ends: (CasADi plugin, plugin options given the tolerance and iteration cap).
SOLVERS: dict[str, Callable[[float, int], tuple[str, dict[str, Any], dict[str, Any]]]] = {
    "ipopt": lambda tol, it: (
        "ipopt",
        {"detect_simple_bounds": True},
        {"print_level": 0, "sb": "yes", "tol": tol, "max_iter": it, "mu_strategy": "adaptive"},
    ),
    "fatrop": lambda tol, it: (
        "fatrop",
        {"structure_detection": "auto", "fatrop": {"print_level": 0, "tol": tol, "max_iter": it}},
        {},
    ),
    "sqp": lambda tol, it: (
        "sqpmethod",
        {
            "qpsol": "qrqp",
            "convexify_strategy": "regularize",
            "max_iter": it,
            "tol_pr": tol,
            "tol_du": tol,
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "detect_simple_bounds": True,
            "qpsol_options": {"print_iter": False, "print_header": False, "error_on_fail": False},
        },
        {},
    ),
}


@dataclass(frozen=True)
class _NLPSymbols:
    """The parameters and decision variables of the NLP, and views of the variables."""

    p0: ca.MX
    h: ca.MX
    w: ca.MX
    d: ca.MX
    ref: ca.MX
    z: ca.MX
    X: ca.MX
    X_next: ca.MX
    x_last: ca.MX
    sigma: ca.MX
    S: ca.MX
    U: ca.MX

    @classmethod
    def create(cls, opti: ca.Opti, m: int, N: int) -> _NLPSymbols:
        """Declare the parameters and the variables of ``opti`` (their order is the NLP's)."""
        p0 = opti.parameter(2)
        h = opti.parameter()
        w = opti.parameter(3 + m)
        d = opti.parameter(m)
        # Rows: target (2), then obstacle i at rows 2+2i, 3+2i; columns: the
        # half-grid t0 + j h / 2, j = 0..2N (even j: nodes, odd j: midpoints).
        ref = opti.parameter(2 * (1 + m), 2 * N + 1)

        # One decision vector, stage by stage: (x_k, sigma_k, theta_k, s_k) for
        # k < N, then x_N. Column k of Z is stage k.
        nz = 4 + m
        z = opti.variable(N * nz + 2)
        Z = ca.reshape(z[: N * nz], nz, N)
        x_last = z[N * nz :]
        X = Z[0:2, :]
        X_next = ca.horzcat(Z[0:2, 1:], x_last)
        sigma, theta, S = Z[2, :], Z[3, :], Z[4:, :]
        U = ca.vertcat(w[2] * sigma, theta)
        return cls(p0, h, w, d, ref, z, X, X_next, x_last, sigma, S, U)


def _stacked(
    blocks: list[tuple[ca.MX, npt.ArrayLike, npt.ArrayLike]],
) -> tuple[ca.MX, np.ndarray, np.ndarray]:
    """The blocks stacked: constraint vector g and its bounds (each broadcast to its block)."""
    g = ca.vertcat(*[b[0] for b in blocks])
    sizes = [b[0].shape[0] for b in blocks]
    lbg = np.concatenate(
        [np.broadcast_to(np.asarray(b[1], float), (n,)) for b, n in zip(blocks, sizes)]
    )
    ubg = np.concatenate(
        [np.broadcast_to(np.asarray(b[2], float), (n,)) for b, n in zip(blocks, sizes)]
    )
    return g, lbg, ubg


def _gap_rows(m: int, N: int) -> np.ndarray:
    """Rows of the dynamics gaps, for their multipliers: stage 0, then the body's."""
    body_rows = 3 + 3 * m
    return np.concatenate(
        [[0, 1], 5 + 2 * m + np.add.outer(body_rows * np.arange(N - 1), [0, 1]).ravel()]
    ).astype(int)


def _solver_function(
    opti: ca.Opti,
    nlp: _NLPSymbols,
    equality: np.ndarray,
    solver: str,
    tolerance: float,
    max_iter: int,
    turn_par: ca.MX | None = None,
    callback: StopCallback | None = None,
) -> ca.Function:
    """Attach the back end to ``opti`` and return the NLP as one function.

    ``(p0, h, w, d, ref, z0, lam_g0) -> (z, f, lam_g)``, with the turn parameters
    ``turn_par`` (6,) after ``ref`` when given; ``equality`` marks the
    equality rows (fatrop's structure detection needs them); ``callback`` is
    IPOPT's iteration callback, if any.
    """
    plugin, options, plugin_options = SOLVERS[solver](tolerance, max_iter)
    if plugin == "fatrop":
        options = {**options, "equality": equality.tolist()}
    if callback is not None:
        options = {**options, "iteration_callback": callback}
    opti.solver(
        plugin,
        {"expand": True, "print_time": False, "error_on_fail": False, **options},
        plugin_options,
    )
    turn = [] if turn_par is None else [turn_par]
    return opti.to_function(
        "pursuit_direct",
        [nlp.p0, nlp.h, nlp.w, nlp.d, nlp.ref, *turn, nlp.z, opti.lam_g],
        [nlp.z, opti.f, opti.lam_g],
    )


class DirectTranscription:
    """A built, parametric NLP for ``n_obstacles`` obstacles and ``nodes`` intervals.

    Parameters
    ----------
    n_obstacles : int
        m.
    nodes : int
        N, the number of intervals.
    safety_epsilon : float
        ε of the margin constraints, m^2.
    tolerance : float
        Convergence tolerance of the solver.
    max_iter : int
        Iteration limit.
    solver : {'ipopt', 'fatrop', 'sqp'}
        Back end (see :data:`SOLVERS`).
    hard_margins : bool, optional
        False (``solver.margin_constraints: barrier-only``, the paper's formulation):
        the nodes' margin constraints get no lower bound (the same rows, so the
        layout stays); the barriers on the midpoints' lifted margins stay.
    interruptible : bool, optional
        Build IPOPT with an iteration callback, so that :meth:`solve` can be given a
        ``stop`` (a deadline; IPOPT only). Its cost is a Python call per iteration.
    turn : bool, optional
        Add the turn term (:meth:`~pursuit_ocp.model.problem.PursuitProblem.turn_cost`
        on the intervals' velocity vectors ``f(u_k)``), its limits a parameter.

    Raises
    ------
    SolverError
        For ``nodes`` < 2, an unknown ``solver``, or ``interruptible`` without IPOPT.
    """

    def __init__(
        self,
        n_obstacles: int,
        nodes: int,
        *,
        safety_epsilon: float = 1e-4,
        tolerance: float = 1e-8,
        max_iter: int = 500,
        solver: str = "ipopt",
        hard_margins: bool = True,
        interruptible: bool = False,
        turn: bool = False,
    ):
        if nodes < 2:
            raise SolverError(f"nodes must be >= 2, got {nodes}")
        if solver not in SOLVERS:
            raise SolverError(f"solver must be one of {sorted(SOLVERS)}, got {solver!r}")
        if interruptible and solver != "ipopt":
            raise SolverError(f"only IPOPT can be interruptible, got {solver!r}")
        t_build = time.perf_counter()
        self.n_obstacles = m = n_obstacles
        self.nodes = N = nodes
        self.safety_epsilon = eps = safety_epsilon
        self.solver = solver
        self.hard_margins, self.turn = hard_margins, turn
        node_lb = eps if hard_margins else -np.inf
        self.problem = prob = PursuitProblem(m)

        opti = ca.Opti()
        nlp = _NLPSymbols.create(opti, m, N)
        X, U, S, h, w, ref = nlp.X, nlp.U, nlp.S, nlp.h, nlp.w, nlp.ref
        step = prob.dynamics.map(N)(X, U)
        mid = X + 0.5 * h * step
        cost = h * ca.sum2(
            prob.stage_cost_lifted.map(N)(mid, U, ref[0:2, 1::2], S, ca.repmat(w, 1, N))
        )
        turn_par = opti.parameter(6) if turn else None
        if turn_par is not None:
            cost += prob.turn_cost(step, turn_par, h)
        opti.minimize(cost)
        g, lbg, ubg = _stacked(self._constraint_blocks(nlp, step, mid, node_lb))
        opti.subject_to(opti.bounded(lbg, g, ubg))
        self._gap_rows = _gap_rows(m, N)
        self._stop = StopCallback(opti.nx, opti.ng, opti.np) if interruptible else None
        self._fn = _solver_function(
            opti, nlp, lbg == ubg, solver, tolerance, max_iter, turn_par, self._stop
        )
        self.n_constraints = g.shape[0]
        self.build_time_s = time.perf_counter() - t_build

    def _constraint_blocks(
        self, nlp: _NLPSymbols, step: ca.MX, mid: ca.MX, node_lb: float
    ) -> list[tuple[ca.MX, npt.ArrayLike, npt.ArrayLike]]:
        """The constraints as ``(expression, lower, upper)`` blocks, in the NLP's row order.

        Each stage's dynamics gap first, then its path constraints (fatrop's
        layout): stage 0 with the start, the body of stages 1..N-1 interleaved,
        then the interception, eq. (2), and the last node's margins.
        """
        m, N, eps = self.n_obstacles, self.nodes, self.safety_epsilon
        prob, ref, d, h = self.problem, nlp.ref, nlp.d, nlp.h
        X, X_next, x_last, sigma, S = nlp.X, nlp.X_next, nlp.x_last, nlp.sigma, nlp.S

        def margins(P, cols):  # g (m, n) at positions P (2, n), obstacles at ref columns
            return prob.margins_along(P, ref[2:, cols], d)

        gap = X_next - X - h * step
        lifted = S - margins(mid, slice(1, 2 * N, 2)) if m else ca.MX(0, N)
        at_nodes = margins(X[:, 1:], slice(2, 2 * N, 2)) if m else ca.MX(0, N - 1)
        # Each stage's dynamics gap first, then its path constraints (fatrop's layout).
        blocks: list[tuple[ca.MX, npt.ArrayLike, npt.ArrayLike]] = [  # (expression, lower, upper)
            (gap[:, 0], 0, 0),
            (X[:, 0] - nlp.p0, 0, 0),
            (sigma[0], 0, SIGMA_MAX),
            (lifted[:, 0], 0, 0),
            (S[:, 0], eps, ca.inf),
        ]
        body = ca.vertcat(gap[:, 1:], sigma[1:], lifted[:, 1:], S[:, 1:], at_nodes)
        body_lb = np.concatenate([[0, 0, 0], np.zeros(m), np.full(m, eps), np.full(m, node_lb)])
        body_ub = np.concatenate([[0, 0, SIGMA_MAX], np.zeros(m), np.full(2 * m, np.inf)])
        blocks.append((ca.vec(body), np.tile(body_lb, N - 1), np.tile(body_ub, N - 1)))
        blocks.append((x_last - ref[0:2, 2 * N], 0, 0))
        if m:
            blocks.append((margins(x_last, slice(2 * N, 2 * N + 1)), node_lb, ca.inf))
        return blocks

    def reference(self, data: ProblemData) -> np.ndarray:
        """Target and obstacle positions on the half-grid, shape (2(1+m), 2N+1), m."""
        return reference_samples(data, self.nodes)

    def _initial_point(
        self,
        data: ProblemData,
        X0: np.ndarray,
        V0: np.ndarray,
        Theta0: np.ndarray,
        ref: np.ndarray,
        *,
        warm: bool,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The decision vector z0 of a guess (arguments as for :meth:`solve`), and its S0.

        Speeds are clipped into ``[0, 0.95 v_max]``; the lifted margins S0 (m, N) start at
        the guess's midpoint margins, floored above ε (further when not ``warm``).
        """
        m, N = self.n_obstacles, self.nodes
        sigma0 = np.clip(np.asarray(V0, float) / data.v_max, 0.0, 0.95)
        S0 = np.zeros((m, N))
        mid = 0.5 * (X0[:, :-1] + X0[:, 1:])
        for i in range(m):
            rel = mid - ref[2 + 2 * i : 4 + 2 * i, 1::2]
            g = np.sum(rel * rel, axis=0) - data.margins[i] ** 2
            floor = 10 * self.safety_epsilon if warm else 0.05 * data.margins[i] ** 2
            S0[i] = np.maximum(g, max(floor, 10 * self.safety_epsilon))
        z0 = np.concatenate(
            [
                np.vstack([X0[:, :-1], sigma0, np.asarray(Theta0, float), S0]).ravel(order="F"),
                X0[:, -1],
            ]
        )
        return z0, S0

    def _evaluation_failed(
        self,
        exc: RuntimeError,
        X0: np.ndarray,
        V0: np.ndarray,
        Theta0: np.ndarray,
        S0: np.ndarray,
        solve_time_s: float,
    ) -> RawSolution:
        """The unsuccessful solution of a solve an evaluation error ended: the guess itself."""
        return RawSolution(
            X=np.asarray(X0, float),
            V=np.asarray(V0, float),
            Theta=np.asarray(Theta0, float),
            S=S0,
            cost=float("nan"),
            lam_dyn=np.zeros((2, self.nodes)),
            lam_g=np.zeros(self.n_constraints),
            status="evaluation_failed: " + str(exc).strip().splitlines()[-1][-100:],
            success=False,
            iterations=-1,
            solve_time_s=solve_time_s,
            solver=self.solver,
        )

    def solve(
        self,
        data: ProblemData,
        X0: np.ndarray,
        V0: np.ndarray,
        Theta0: np.ndarray,
        *,
        reference: np.ndarray | None = None,
        lam_g: np.ndarray | None = None,
        stop: Callable[[int], bool] | None = None,
    ) -> RawSolution:
        """Solve from an initial guess.

        Parameters
        ----------
        data : ProblemData
            Must have ``n_obstacles == self.n_obstacles``.
        X0 : ndarray, shape (2, N+1)
            Position guess, m.
        V0, Theta0 : ndarray, shape (N,)
            Speed (m/s) and heading (rad) guesses; speeds are clipped into
            ``[0, 0.95 v_max]``.
        reference : ndarray, optional
            Precomputed :meth:`reference` (saves re-evaluating the laws).
        lam_g : ndarray, shape (n_constraints,), optional
            Constraint multipliers of a previous solution: a warm start (the
            lifted margins then start at their exact values).
        stop : callable, optional
            ``stop(k) -> bool``, asked after IPOPT's iteration k: True ends the solve
            unconverged (status ``User_Requested_Stop``). Needs ``interruptible``.
        """
        m, N = self.n_obstacles, self.nodes
        if data.n_obstacles != m:
            raise SolverError(f"data has {data.n_obstacles} obstacles, this transcription {m}")
        ref = self.reference(data) if reference is None else reference
        h = (data.t_final - data.t0) / N
        z0, S0 = self._initial_point(data, X0, V0, Theta0, ref, warm=lam_g is not None)
        if stop is not None and self._stop is None:
            raise SolverError("stop needs a transcription built with interruptible=True")
        if self._stop is not None:
            self._stop.stop, self._stop.calls = stop, 0
        t = time.perf_counter()
        try:
            out = self._fn(
                data.start,
                h,
                data.weights,
                data.margins,
                ref,
                *([data.turn_parameters()] if self.turn else []),
                z0,
                np.zeros(self.n_constraints) if lam_g is None else lam_g,
            )
        except RuntimeError as exc:  # an evaluation error inside the solver: data, not a crash
            return self._evaluation_failed(exc, X0, V0, Theta0, S0, time.perf_counter() - t)
        elapsed = time.perf_counter() - t
        stats = self._fn.stats()
        z, f, lam_g = (np.array(o, dtype=float).ravel() for o in out)
        Z = z[: N * (4 + m)].reshape(4 + m, N, order="F")
        X = np.column_stack([Z[0:2], z[N * (4 + m) :]])
        status = str(stats.get("return_status", "unknown"))
        finite = bool(np.all(np.isfinite(z)) and np.isfinite(f).all())
        return RawSolution(
            X=X,
            V=data.v_max * Z[2],
            Theta=Z[3],
            S=Z[4:],
            cost=float(f[0]),
            lam_dyn=lam_g[self._gap_rows].reshape(2, N, order="F"),
            lam_g=lam_g,
            status=status,
            success=bool(stats.get("success", False)) and finite,
            iterations=int(stats.get("iter_count", -1)),
            solve_time_s=elapsed,
            solver=self.solver,
        )
