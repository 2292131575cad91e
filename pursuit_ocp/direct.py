"""Direct method: the OCP transcribed with CasADi's Opti stack.

Transcription. Controls ``(v, theta)`` are constant on each of N equal
intervals, so the unicycle's motion over an interval is exactly a straight
segment, ``p_{k+1} = p_k + h v_k (cos theta_k, sin theta_k)``. The running cost
is integrated by the midpoint rule (second order). The obstacle barriers are
written on lifted variables ``s_k = g(p_mid,k) >= eps`` and the speed as
``v = v_max * sigma`` with ``0 <= sigma <= 1 - 1e-6``: both are simple bounds,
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
and the sampled target/obstacle trajectories — and cached, so replans and
weight sweeps re-solve without rebuilding.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .problem import ProblemData, PursuitProblem

__all__ = ["DirectTranscription", "get_transcription", "RawSolution", "SOLVERS"]

SIGMA_MAX = 1.0 - 1e-6

#: Solver back ends: (CasADi plugin, plugin options given the tolerance and iteration cap).
SOLVERS = {
    "ipopt": lambda tol, it: ("ipopt", {"detect_simple_bounds": True}, {
        "print_level": 0, "sb": "yes", "tol": tol, "max_iter": it, "mu_strategy": "adaptive"}),
    "fatrop": lambda tol, it: ("fatrop", {"structure_detection": "auto", "fatrop": {
        "print_level": 0, "tol": tol, "max_iter": it}}, {}),
    "sqp": lambda tol, it: ("sqpmethod", {
        "qpsol": "qrqp", "convexify_strategy": "regularize", "max_iter": it,
        "tol_pr": tol, "tol_du": tol, "print_header": False, "print_iteration": False,
        "print_status": False, "detect_simple_bounds": True,
        "qpsol_options": {"print_iter": False, "print_header": False, "error_on_fail": False}},
        {}),
}


@dataclass(frozen=True)
class RawSolution:
    """One NLP solve. Arrays: ``X`` (2, N+1) m; ``V``, ``Theta`` (N,);
    ``S`` (m, N) m^2; ``lam_dyn`` (2, N), multipliers of the dynamics
    constraints ``p_{k+1} - p_k - h f_k = 0``."""

    X: np.ndarray
    V: np.ndarray
    Theta: np.ndarray
    S: np.ndarray
    cost: float
    lam_dyn: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_time_s: float
    solver: str = "ipopt"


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
    """

    def __init__(self, n_obstacles: int, nodes: int, *, safety_epsilon: float = 1e-4,
                 tolerance: float = 1e-8, max_iter: int = 500, solver: str = "ipopt"):
        if nodes < 2:
            raise ValueError(f"nodes must be >= 2, got {nodes}")
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {sorted(SOLVERS)}, got {solver!r}")
        t_build = time.perf_counter()
        self.n_obstacles = m = n_obstacles
        self.nodes = N = nodes
        self.safety_epsilon = eps = safety_epsilon
        self.solver = solver
        self.problem = prob = PursuitProblem(m)

        opti = ca.Opti()
        p0 = opti.parameter(2)
        h = opti.parameter()
        w = opti.parameter(3 + m)
        d = opti.parameter(m)
        # Rows: target (2), then obstacle i at rows 2+2i, 3+2i; columns: the
        # half-grid t0 + j h / 2, j = 0..2N (even j: nodes, odd j: midpoints).
        ref = opti.parameter(2 * (1 + m), 2 * N + 1)

        def obstacles_at(j):
            return ca.horzcat(*[ref[2 + 2 * i:4 + 2 * i, j] for i in range(m)])

        X, U, S, dyn = [], [], [], []
        for k in range(N + 1):
            X.append(opti.variable(2))
            if k < N:
                U.append(opti.variable(2))  # (sigma, theta)
                S.append(opti.variable(m))
        cost = 0
        for k in range(N):
            u = ca.vertcat(w[2] * U[k][0], U[k][1])
            step = prob.dynamics(X[k], u)
            mid = X[k] + 0.5 * h * step
            cost += h * prob.stage_cost_lifted(mid, u, ref[0:2, 2 * k + 1], S[k], w)
            gap = X[k + 1] == X[k] + h * step
            opti.subject_to(gap)  # the stage's dynamics gap first, then its path constraints
            dyn.append(gap)
            if k == 0:
                opti.subject_to(X[0] == p0)
            opti.subject_to(opti.bounded(0, U[k][0], SIGMA_MAX))
            if m:
                opti.subject_to(S[k] == prob.margins(mid, obstacles_at(2 * k + 1), d))
                opti.subject_to(S[k] >= eps)
                if k > 0:
                    opti.subject_to(prob.margins(X[k], obstacles_at(2 * k), d) >= eps)
        opti.subject_to(X[N] == ref[0:2, 2 * N])
        if m:
            opti.subject_to(prob.margins(X[N], obstacles_at(2 * N), d) >= eps)
        opti.minimize(cost)

        plugin, options, plugin_options = SOLVERS[solver](tolerance, max_iter)
        opti.solver(plugin, {"expand": True, "print_time": False, "error_on_fail": False,
                             **options}, plugin_options)
        Xm, Sm = ca.horzcat(*X), (ca.horzcat(*S) if m else ca.MX(0, N))
        Um = ca.horzcat(*U)
        self._fn = opti.to_function(
            "pursuit_direct", [p0, h, w, d, ref, Xm, Um, Sm],
            [Xm, Um, Sm, opti.f, ca.horzcat(*[opti.dual(c) for c in dyn])])
        self.build_time_s = time.perf_counter() - t_build

    def half_grid(self, data: ProblemData) -> np.ndarray:
        """Times ``t0 + j h / 2``, j = 0..2N, shape (2N+1,), s."""
        return np.linspace(data.t0, data.t_final, 2 * self.nodes + 1)

    def reference(self, data: ProblemData) -> np.ndarray:
        """Target and obstacle positions on the half-grid, shape (2(1+m), 2N+1), m."""
        tg = self.half_grid(data)
        rows = [np.asarray(data.target(tg)).T]
        rows += [o.T for o in data.obstacle_positions(tg)]
        return np.vstack(rows)

    def solve(self, data: ProblemData, X0: np.ndarray, V0: np.ndarray, Theta0: np.ndarray,
              *, reference: np.ndarray | None = None) -> RawSolution:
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
        """
        m, N = self.n_obstacles, self.nodes
        if data.n_obstacles != m:
            raise ValueError(f"data has {data.n_obstacles} obstacles, this transcription {m}")
        ref = self.reference(data) if reference is None else reference
        h = (data.t_final - data.t0) / N
        sigma0 = np.clip(np.asarray(V0, float) / data.v_max, 0.0, 0.95)
        S0 = np.zeros((m, N))
        mid = 0.5 * (X0[:, :-1] + X0[:, 1:])
        for i in range(m):
            rel = mid - ref[2 + 2 * i:4 + 2 * i, 1::2]
            g = np.sum(rel * rel, axis=0) - data.margins[i] ** 2
            S0[i] = np.maximum(g, max(0.05 * data.margins[i] ** 2, 10 * self.safety_epsilon))
        U0 = np.vstack([sigma0, np.asarray(Theta0, float)])
        t = time.perf_counter()
        try:
            out = self._fn(data.start, h, data.weights, data.margins, ref, X0, U0, S0)
        except RuntimeError as exc:  # an evaluation error inside the solver: data, not a crash
            return RawSolution(
                X=np.asarray(X0, float), V=np.asarray(V0, float), Theta=U0[1], S=S0,
                cost=float("nan"), lam_dyn=np.zeros((2, N)),
                status="evaluation_failed: " + str(exc).strip().splitlines()[-1][-100:],
                success=False, iterations=-1, solve_time_s=time.perf_counter() - t,
                solver=self.solver)
        elapsed = time.perf_counter() - t
        stats = self._fn.stats()
        Xs, Us, Ss, f, lam_dyn = (np.array(o, dtype=float) for o in out)
        status = str(stats.get("return_status", "unknown"))
        finite = bool(np.all(np.isfinite(Xs)) and np.isfinite(f).all())
        return RawSolution(
            X=Xs.reshape(2, N + 1), V=data.v_max * Us[0], Theta=Us[1],
            S=Ss.reshape(m, N), cost=float(f.item()), lam_dyn=lam_dyn.reshape(2, N),
            status=status, success=bool(stats.get("success", False)) and finite,
            iterations=int(stats.get("iter_count", -1)), solve_time_s=elapsed,
            solver=self.solver)


@lru_cache(maxsize=32)
def _cached(n_obstacles: int, nodes: int, safety_epsilon: float, tolerance: float, solver: str):
    return DirectTranscription(n_obstacles, nodes, safety_epsilon=safety_epsilon,
                               tolerance=tolerance, solver=solver)


def get_transcription(n_obstacles: int, nodes: int, *, safety_epsilon: float = 1e-4,
                      tolerance: float = 1e-8, solver: str = "ipopt"
                      ) -> tuple[DirectTranscription, float]:
    """A built transcription, from the cache when one exists.

    Returns
    -------
    transcription : DirectTranscription
    build_time_s : float
        Time spent building for this call: 0 when it came from the cache.
    """
    hits = _cached.cache_info().hits
    tr = _cached(int(n_obstacles), int(nodes), float(safety_epsilon), float(tolerance), solver)
    return tr, (0.0 if _cached.cache_info().hits > hits else tr.build_time_s)
