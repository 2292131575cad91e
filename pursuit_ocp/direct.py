"""Direct method: the OCP transcribed with CasADi's Opti stack, solved by IPOPT.

Transcription. Controls ``(v, theta)`` are constant on each of N equal
intervals, so the unicycle's motion over an interval is exactly a straight
segment, ``p_{k+1} = p_k + h v_k (cos theta_k, sin theta_k)``. The running cost
is integrated by the midpoint rule (second order). The obstacle barriers are
written on lifted variables ``s_k = g(p_mid,k) >= eps`` and the velocity as
``v = v_max * sigma`` with ``0 <= sigma <= 1 - 1e-6``: both are simple bounds
that IPOPT keeps strictly satisfied at every iterate, so the logarithms are
defined from any initial guess (a straight line through an obstacle included)
and no relaxed phase is needed. Explicit margin constraints ``g >= eps`` also
hold at every node.

The NLP is built once per (m obstacles, N, options) with everything that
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

__all__ = ["DirectTranscription", "get_transcription", "RawSolution"]

SIGMA_MAX = 1.0 - 1e-6
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class RawSolution:
    """One NLP solve. Arrays: ``X`` (2, N+1) m; ``V``, ``Theta`` (N,);
    ``S`` (m, N) m^2; ``lam_dyn`` (2, N), multipliers of the dynamics."""

    X: np.ndarray
    V: np.ndarray
    Theta: np.ndarray
    S: np.ndarray
    cost: float
    lam_dyn: np.ndarray
    lam_g: np.ndarray
    status: str
    success: bool
    iterations: int
    solve_time_s: float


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
        IPOPT ``tol``.
    max_iter : int
        IPOPT iteration limit.
    """

    def __init__(self, n_obstacles: int, nodes: int, *, safety_epsilon: float = 1e-4,
                 tolerance: float = 1e-8, max_iter: int = 500):
        if nodes < 2:
            raise ValueError(f"nodes must be >= 2, got {nodes}")
        t_build = time.perf_counter()
        self.n_obstacles = m = n_obstacles
        self.nodes = N = nodes
        self.safety_epsilon = safety_epsilon
        self.problem = prob = PursuitProblem(m)

        opti = ca.Opti()
        X = opti.variable(2, N + 1)
        sigma = opti.variable(1, N)
        theta = opti.variable(1, N)
        S = opti.variable(m, N)
        p0 = opti.parameter(2)
        h = opti.parameter()
        w = opti.parameter(3 + m)
        d = opti.parameter(m)
        # Rows: target (2), then obstacle i at rows 2+2i, 3+2i; columns: the
        # half-grid t0 + j h / 2, j = 0..2N (even j: nodes, odd j: midpoints).
        ref = opti.parameter(2 * (1 + m), 2 * N + 1)

        v = w[2] * sigma
        U = ca.vertcat(v, theta)
        step = prob.dynamics.map(N)(X[:, :-1], U)
        mid = X[:, :-1] + 0.5 * h * step
        tar_mid = ref[0:2, 1::2]
        obs_cols = lambda cols: [ref[2 + 2 * i:4 + 2 * i, cols] for i in range(m)]  # noqa: E731

        stage = prob.stage_cost_lifted.map(N)(mid, U, tar_mid, S, ca.repmat(w, 1, N))
        opti.minimize(h * ca.sum2(stage))

        dyn = X[:, 1:] == X[:, :-1] + h * step
        opti.subject_to(dyn)
        opti.subject_to(X[:, 0] == p0)
        opti.subject_to(X[:, N] == ref[0:2, 2 * N])
        opti.subject_to(opti.bounded(0, sigma, SIGMA_MAX))
        if m:
            g_fn = prob.margins
            mid_obs = obs_cols(slice(1, 2 * N, 2))
            node_obs = obs_cols(slice(2, 2 * N + 1, 2))
            for k in range(N):
                P_mid = ca.horzcat(*[c[:, k] for c in mid_obs])
                P_node = ca.horzcat(*[c[:, k] for c in node_obs])
                opti.subject_to(S[:, k] == g_fn(mid[:, k], P_mid, d))
                opti.subject_to(g_fn(X[:, k + 1], P_node, d) >= safety_epsilon)
            opti.subject_to(ca.vec(S) >= safety_epsilon)

        opti.solver("ipopt", {
            "expand": True, "detect_simple_bounds": True, "print_time": False,
            "error_on_fail": False,
        }, {
            "print_level": 0, "sb": "yes", "tol": tolerance, "max_iter": max_iter,
            "mu_strategy": "adaptive",
        })
        self._fn = opti.to_function(
            "pursuit_direct",
            [p0, h, w, d, ref, X, sigma, theta, S],
            [X, sigma, theta, S, opti.f, opti.dual(dyn), opti.lam_g],
        )
        self.build_time_s = time.perf_counter() - t_build

    def half_grid(self, data: ProblemData) -> np.ndarray:
        """Times ``t0 + j h / 2``, j = 0..2N, shape (2N+1,), s."""
        return np.linspace(data.t0, data.t_final, 2 * self.nodes + 1)

    def reference(self, data: ProblemData) -> np.ndarray:
        """Target and obstacle positions on the half-grid, shape (2(1+m), 2N+1), m."""
        tg = self.half_grid(data)
        rows = [np.asarray(data.target(tg)).T]
        rows += [o.transpose(1, 0) for o in data.obstacle_positions(tg)]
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
            ``[0, v_max)``.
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
        if m:
            mid = 0.5 * (X0[:, :-1] + X0[:, 1:])
            for i in range(m):
                rel = mid - ref[2 + 2 * i:4 + 2 * i, 1::2]
                g = np.sum(rel * rel, axis=0) - data.margins[i] ** 2
                S0[i] = np.maximum(g, max(0.05 * data.margins[i] ** 2, 10 * self.safety_epsilon))
        t = time.perf_counter()
        out = self._fn(data.start, h, data.weights, data.margins, ref, X0, sigma0, Theta0, S0)
        elapsed = time.perf_counter() - t
        stats = self._fn.stats()
        Xs, sig, th, Ss, f, lam_dyn, lam_g = (np.array(o, dtype=float) for o in out)
        status = str(stats.get("return_status", "unknown"))
        return RawSolution(
            X=Xs.reshape(2, N + 1), V=data.v_max * sig.ravel(), Theta=th.ravel(),
            S=Ss.reshape(m, N), cost=float(f.item()), lam_dyn=lam_dyn.reshape(2, N),
            lam_g=lam_g.ravel(), status=status,
            success=status in SUCCESS_STATUSES and bool(np.all(np.isfinite(Xs))),
            iterations=int(stats.get("iter_count", -1)), solve_time_s=elapsed)


@lru_cache(maxsize=32)
def _cached(n_obstacles: int, nodes: int, safety_epsilon: float, tolerance: float):
    return DirectTranscription(n_obstacles, nodes, safety_epsilon=safety_epsilon,
                               tolerance=tolerance)


def get_transcription(n_obstacles: int, nodes: int, *, safety_epsilon: float = 1e-4,
                      tolerance: float = 1e-8) -> tuple[DirectTranscription, float]:
    """A built transcription, from the cache when one exists.

    Returns
    -------
    transcription : DirectTranscription
    build_time_s : float
        Time spent building for this call: 0 when it came from the cache.
    """
    hits = _cached.cache_info().hits
    tr = _cached(int(n_obstacles), int(nodes), float(safety_epsilon), float(tolerance))
    return tr, (0.0 if _cached.cache_info().hits > hits else tr.build_time_s)
