"""ICQO: the integrated optimal-control planner with quadratic penalties (the paper's [27]).

The paper's second line of comparison (Sec. 5.3, laboratory experiment, Figs. 10-11)
is against an integrated control method that plans velocity and steering in one
optimal control problem, like eq. (5), but with *quadratic* costs in place of
the logarithmic barriers. Here that problem is::

    J_Q = integral_{t0}^{T_int} [ w_u v^2 + w_d |p - q|^2
                                  + sum_i w_b,i max(0, r_i^2 - |p - o_i|^2)^2 ] dt

subject to ``p' = v (cos theta, sin theta)`` (``PursuitProblem.dynamics``),
``p(t0) = start``, ``p(T_int) = q(T_int)`` (eq. 2), ``0 <= v <= v_max`` as a
hard bound and ``|p - o_i|^2 - (d_i + b)^2 >= eps`` (``PursuitProblem.margins``)
as hard constraints at every node and midpoint, with a buffer ``b``
(``margin_buffer``, default 0.05 m) so that the straight segments between the
checked points and the robot's tracking error stay outside ``d_i``. ``r_i = d_i + influence`` is the
radius inside which the quadratic obstacle penalty acts (C^1, zero outside).

Transcription as in :mod:`pursuit_ocp.solvers.transcription` (written separately, compact):
piecewise-constant ``(v, theta)`` on N equal intervals (exact straight
segments), midpoint-rule cost, target/obstacle trajectories sampled on the half
grid as parameters; the NLP is built once per (m, N) and cached; IPOPT solves it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from ..initial import Guess, homotopy_guesses
from ...model.problem import ProblemData, PursuitProblem
from ...model.solution import PlanResult, SolverStats, Trajectory
from ...solvers.base import SIGMA_MAX, cached_build

__all__ = ["ICQOTranscription", "ICQOPlanner", "ICQOPlan"]


class ICQOTranscription:
    """The built, parametric NLP of J_Q for ``n_obstacles`` obstacles and ``nodes`` intervals.

    Parameters
    ----------
    n_obstacles, nodes : int
        m and N.
    safety_epsilon : float
        eps of the margin constraints, m^2.
    tolerance : float
        IPOPT tolerance.
    max_iter : int
    """

    def __init__(
        self,
        n_obstacles: int,
        nodes: int,
        *,
        safety_epsilon: float = 1e-4,
        tolerance: float = 1e-6,
        max_iter: int = 500,
    ):
        t_build = time.perf_counter()
        m, N = self.n_obstacles, self.nodes = int(n_obstacles), int(nodes)
        prob = PursuitProblem(m)
        opti = ca.Opti()
        p0, h = opti.parameter(2), opti.parameter()
        w = opti.parameter(3 + m)  # (w_d, w_u, v_max, w_b_1..m)
        d, r = opti.parameter(m), opti.parameter(m)
        ref = opti.parameter(2 * (1 + m), 2 * N + 1)  # rows as in direct.py, half grid
        X, V, Th = opti.variable(2, N + 1), opti.variable(1, N), opti.variable(1, N)

        step = prob.dynamics.map(N)(X[:, :-1], ca.vertcat(V, Th))
        mid = X[:, :-1] + 0.5 * h * step

        def margins(P, cols):
            obs = ca.reshape(ref[2:, cols], 2, m * P.shape[1])
            return prob.margins.map(P.shape[1])(P, obs, ca.repmat(d, 1, P.shape[1]))

        err = mid - ref[0:2, 1::2]
        stage = w[1] * V**2 + w[0] * ca.sum1(err * err)
        if m:
            g_mid = margins(mid, slice(1, 2 * N, 2))
            excess = ca.fmax(0, ca.repmat(r * r - d * d, 1, N) - g_mid)
            stage = stage + ca.mtimes(w[3:].T, excess**2)
            opti.subject_to(ca.vec(g_mid) >= safety_epsilon)
            opti.subject_to(ca.vec(margins(X[:, 1:], slice(2, 2 * N + 1, 2))) >= safety_epsilon)
        opti.minimize(h * ca.sum2(stage))
        opti.subject_to(X[:, 0] == p0)
        opti.subject_to(X[:, 1:] == X[:, :-1] + h * step)
        opti.subject_to(X[:, N] == ref[0:2, 2 * N])
        opti.subject_to(opti.bounded(0, V, SIGMA_MAX * w[2]))
        opti.solver(
            "ipopt",
            {"expand": True, "print_time": False, "error_on_fail": False},
            {
                "print_level": 0,
                "sb": "yes",
                "tol": tolerance,
                "max_iter": max_iter,
                "mu_strategy": "adaptive",
            },
        )
        self._fn = opti.to_function("icqo", [p0, h, w, d, r, ref, X, V, Th], [X, V, Th, opti.f])
        self.build_time_s = time.perf_counter() - t_build

    def solve(
        self, data: ProblemData, guess: Guess, *, w_u: float, influence: float, margin_buffer=0.0
    ) -> dict:
        """Solve from one guess (penalty radius ``d_i + influence``, hard margin
        ``d_i + margin_buffer``); returns ``X (2, N+1), V, Theta (N,), cost, status,
        success, iterations, solve_time_s``."""
        N = self.nodes
        tg = np.linspace(data.t0, data.t_final, 2 * N + 1)
        ref = np.vstack(
            [np.asarray(data.target(tg)).T] + [o.T for o in data.obstacle_positions(tg)]
        )
        w = np.concatenate([[data.w_d, w_u, data.v_max], data.w_b])
        X0, V0, T0 = _resample(guess, N)
        V0 = np.clip(V0, 0.0, 0.95 * data.v_max)
        d = np.asarray(data.margins, float)
        wall = time.perf_counter()
        try:
            X, V, Th, f = (
                np.array(o, float)
                for o in self._fn(
                    data.start,
                    (data.t_final - data.t0) / N,
                    w,
                    d + margin_buffer,
                    d + influence,
                    ref,
                    X0,
                    V0[None, :],
                    T0[None, :],
                )
            )
        except RuntimeError as exc:  # an evaluation error: data, not a crash
            return {
                "X": X0,
                "V": V0,
                "Theta": T0,
                "cost": float("nan"),
                "success": False,
                "status": "evaluation_failed: " + str(exc).splitlines()[-1][-80:],
                "iterations": 0,
                "solve_time_s": time.perf_counter() - wall,
            }
        stats = self._fn.stats()
        finite = bool(np.all(np.isfinite(X)) and np.isfinite(f).all())
        return {
            "X": X,
            "V": V.ravel(),
            "Theta": Th.ravel(),
            "cost": float(f.ravel()[0]),
            "success": bool(stats.get("success", False)) and finite,
            "status": str(stats.get("return_status", "unknown")),
            "iterations": int(stats.get("iter_count", 0)),
            "solve_time_s": time.perf_counter() - wall,
        }


@cached_build(maxsize=16)
def _transcription(m: int, N: int, eps: float, tol: float) -> ICQOTranscription:
    return ICQOTranscription(m, N, safety_epsilon=eps, tolerance=tol)


@dataclass(frozen=True, kw_only=True)
class ICQOPlan(PlanResult):
    """The :class:`~pursuit_ocp.model.solution.PlanResult` of :class:`ICQOPlanner`.

    Attributes
    ----------
    w_u : float
        Weight of the quadratic effort ``v^2`` used, (cost units) s/m^2.
    influence : float
        ``r_i - d_i``, how far beyond the margin the obstacle penalty acted, m.
    """

    w_u: float
    influence: float


def _resample(guess: Guess, N: int):
    """A guess on N intervals (guesses built for another N are interpolated)."""
    n = guess.X.shape[1] - 1
    if n == N:
        return (
            np.asarray(guess.X, float),
            np.asarray(guess.V, float),
            np.asarray(guess.Theta, float),
        )
    s, sn = np.linspace(0, 1, n + 1), np.linspace(0, 1, N + 1)
    X = np.vstack([np.interp(sn, s, guess.X[0]), np.interp(sn, s, guess.X[1])])
    mids, midn = 0.5 * (s[1:] + s[:-1]), 0.5 * (sn[1:] + sn[:-1])
    return X, np.interp(midn, mids, guess.V), np.interp(midn, mids, guess.Theta)


@dataclass(frozen=True)
class ICQOPlanner:
    """ICQO as a :data:`~pursuit_ocp.planning.plan.Planner` (see the module docstring).

    Parameters
    ----------
    nodes : int
        N, intervals of the transcription (the scenario's ``solver.nodes`` in
        :func:`~pursuit_ocp.planning.baselines.catalog.make_planner`).
    w_u : float, optional
        Weight of the quadratic effort ``v^2`` (default: the scenario's ``w_v``,
        the weight the log-barrier puts on its velocity term).
    influence : float
        ``r_i - d_i``: how far beyond the margin the obstacle penalty acts, m (default 0.5).
    margin_buffer : float
        b, added to d_i in the hard margin constraints, m (default 0.05; reduced
        to half the clearance of the start or the predicted end where that is less).
    max_starts : int
        Starts of the multi-start search when no initial guesses are given.
    safety_epsilon, tolerance : float
        Margin slack (m^2) and IPOPT tolerance.
    """

    nodes: int = 50
    w_u: Optional[float] = None
    influence: float = 0.5
    margin_buffer: float = 0.05
    max_starts: int = 8
    safety_epsilon: float = 1e-4
    tolerance: float = 1e-6
    method = "icqo"

    def __call__(self, data: ProblemData, initial_guesses=None) -> ICQOPlan:
        """Plan from ``initial_guesses`` (a warm start) or a multi-start search.

        Returns
        -------
        ICQOPlan
            The cheapest converged solution (``cost`` = J_Q, its own objective);
            ``success`` False with the least-bad iterate when none converged.
        """
        tr, build = _transcription(
            data.n_obstacles, int(self.nodes), float(self.safety_epsilon), float(self.tolerance)
        )
        guesses = (
            list(initial_guesses)
            if initial_guesses
            else homotopy_guesses(data, self.nodes, max_starts=self.max_starts)
        )
        w_u = float(data.w_v if self.w_u is None else self.w_u)
        # The buffer never makes the start or the predicted end infeasible.
        ends = data.obstacle_positions(np.array([data.t0, data.t_final]))
        clear = np.hypot(*(ends - np.stack([data.start, data.target_end()])).transpose(2, 0, 1))
        buffer = (
            np.clip(0.5 * (clear.min(axis=1, initial=np.inf) - data.margins), 0, self.margin_buffer)
            if data.n_obstacles
            else np.zeros(0)
        )
        sols = [
            tr.solve(data, g, w_u=w_u, influence=self.influence, margin_buffer=buffer)
            for g in guesses
        ]
        good = [s for s in sols if s["success"]]
        finite = [s for s in sols if np.isfinite(s["cost"])]
        best = min(
            good or finite or sols, key=lambda s: s["cost"] if np.isfinite(s["cost"]) else np.inf
        )
        N = self.nodes
        traj = Trajectory(
            t=np.linspace(data.t0, data.t_final, N + 1),
            x=best["X"][0],
            y=best["X"][1],
            v=np.append(best["V"], best["V"][-1]),
            theta=np.append(best["Theta"], best["Theta"][-1]),
            piecewise_constant_controls=True,
        )
        stats = SolverStats(
            "ipopt",
            best["status"],
            sum(s["iterations"] for s in sols),
            sum(s["solve_time_s"] for s in sols),
            build,
            n_starts=len(sols),
            n_local_optima=len(good),
        )
        message = (
            f"icqo: best of {len(good)} converged starts of {len(sols)}"
            if good
            else f"icqo: no start converged ({', '.join(sorted({s['status'] for s in sols}))})"
        )
        return ICQOPlan(
            bool(good),
            best["status"],
            message,
            "icqo",
            traj,
            float(best["cost"]) if np.isfinite(best["cost"]) else float("nan"),
            stats,
            w_u=w_u,
            influence=self.influence,
        )
