"""The fast path: Newton's method on the transcription condensed to positions.

The direct transcription (:mod:`pursuit_ocp.direct`) has controls
``(v_k, theta_k)`` constant on each interval, so interval k is the straight
segment from ``p_k`` to ``p_k+1`` and the controls *are* the segment:
``v_k = |p_k+1 - p_k| / h``, ``theta_k = atan2(...)``. Both end points are
fixed (start, and the interception constraint eq. (2)), so the same discrete
problem is an *unconstrained* minimisation over the interior nodes
``P = (p_1, ..., p_N-1)`` — the same objective (midpoint rule, the barriers
of :class:`~pursuit_ocp.problem.PursuitProblem`) at the same points, with the
simple bounds of the lifted formulation (``v <= SIGMA_MAX v_max``, margins
``>= eps`` at midpoints and nodes) kept as the domain of the line search.

Interval k's cost depends on ``p_k`` and ``p_k+1`` only, so the Hessian in
``P`` is block tridiagonal (2x2 blocks): a symmetric band of half-width 3.
Each Newton step is one banded Cholesky factorisation, O(N) in time and
memory; a failed factorisation (the margin barriers are concave along the
obstacle) is repaired by a Levenberg shift, and the step is damped by an
Armijo backtracking that never leaves the domain. At the solution the
Hessian is positive definite unshifted: a strict local minimum of the same
NLP IPOPT solves, whose KKT multipliers follow in closed form.

Standing still (``v_k = 0``, the bound ``v >= 0`` of the control
formulation active) is a kink of ``|p_k+1 - p_k|``; it is handled as an
active set (:mod:`pursuit_ocp.standstill` merges the nodes of standing
intervals): an interval the search drives to a standstill is made to stand,
and one that would rather move is released (:func:`~pursuit_ocp.standstill.releases`,
the subgradient test of the kink). A guess outside the domain (through an
obstacle, faster than the barrier) is entered by continuation in the margins
and the velocity barrier (:meth:`CondensedNewton._enter`).

What it cannot do, it reports as non-convergence and the planner fails over
to IPOPT: guesses it cannot enter (crawling just above a standstill), optima
where a node presses its margin bound (the nodes' margins are bounds without a
barrier), and searches that stall.
"""
from __future__ import annotations

import hashlib
import threading
import time
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from . import jit
from .standstill import Grouping, headings, merged, releases, split, standing_multipliers
from .transcription import SIGMA_MAX, RawSolution, reference_samples
from ..model.problem import ProblemData, PursuitProblem

__all__ = ["CondensedNewton"]

#: Armijo sufficient-decrease constant and the smallest step tried.
ARMIJO = 1e-4
MIN_STEP = 1e-12
#: Relative size of the rounding error of J (N terms of order |J|/N, summed).
ROUNDING = 1e-13
#: Room to the domain's edge, as a fraction of the starting room, below which damped
#: steps mean a bound without a barrier is being pressed.
PINNED = 1e-3
#: Slower than this fraction of v_max, damped steps mean a standstill optimum
#: is being approached (v = 0 is a kink here): IPOPT handles that better.
STANDSTILL = 0.02
#: A guess outside the domain is entered by continuation only if it moves faster
#: than the first fraction of v_max (slower may mean waiting); the continuation's
#: velocity barrier starts with the guess's fastest interval at the second.
GUESS_SPEEDS = (0.02, 0.9)
#: A solver compiles its functions in the background (:mod:`pursuit_ocp.jit`;
#: once per machine, ~10x faster evaluation after) once it has spent this
#: fraction of the expected compile time solving ...
JIT_AFTER = 0.1
#: ... which is about this many seconds per instruction of its functions (gcc -O1 here).
COMPILE_S_PER_INSTRUCTION = 2e-4
#: Most changes of the standing set in one solve, and the length (in units of
#: h v_max) by which a released interval's nodes are split apart.
ACTIVE_SET_CHANGES, SPLIT = 12, 0.05
#: Margin continuation: each round closes this fraction of the gap between the
#: margin in force and the path's clearance, for at most this many rounds.
MARGIN_GROWTH, MARGIN_ROUNDS = 0.8, 40
#: A raised velocity barrier that falls by less than this fraction in a round is stalling.
MIN_SPEED_DROP = 0.05


class CondensedNewton:
    """A built Newton solver for ``n_obstacles`` obstacles and ``nodes`` intervals.

    Same constructor arguments and :meth:`solve` signature as
    :class:`~pursuit_ocp.direct.DirectTranscription`, so the planner can use
    either; ``solver`` is ``'newton'``.

    Parameters
    ----------
    n_obstacles : int
        m.
    nodes : int
        N >= 2, the number of intervals.
    safety_epsilon : float
        ε of the margin bounds, m^2.
    tolerance : float
        Convergence tolerance: stop when the gradient's largest entry is
        below it (as IPOPT's dual infeasibility) and the Newton decrement
        ``g^T H^-1 g / 2`` (the predicted cost reduction) below
        ``1e-3 * tolerance * max(1, |J|)``, with H positive definite unshifted.
    max_iter : int
        Iteration limit.
    """

    solver = "newton"

    def __init__(self, n_obstacles: int, nodes: int, *, safety_epsilon: float = 1e-4,
                 tolerance: float = 1e-8, max_iter: int = 80):
        if nodes < 2:
            raise ValueError(f"nodes must be >= 2, got {nodes}")
        t_build = time.perf_counter()
        self.n_obstacles = m = n_obstacles
        self.nodes = N = nodes
        self.safety_epsilon = eps = safety_epsilon
        self.tolerance = tolerance
        self.max_iter = max_iter
        prob = PursuitProblem(m)

        n_ref = 2 * (1 + m) * (2 * N + 1)
        # Parameters, one vector: p0 (2), p_N (2), h, w (3+m), d (m), reference
        # (column-major), and which intervals move (1) or stand still (0, the active set).
        self._margin_slots = slice(8 + m, 8 + 2 * m)
        self._v_max_slot = 7
        self._moving_slots = slice(8 + 2 * m + n_ref, 8 + 2 * m + n_ref + N)
        par = ca.SX.sym("par", 8 + 2 * m + n_ref + N)
        p0, p_end, h = par[0:2], par[2:4], par[4]
        w = par[5:8 + m]
        d = par[self._margin_slots]
        ref = ca.reshape(par[8 + 2 * m:8 + 2 * m + n_ref], 2 * (1 + m), 2 * N + 1)
        moving = par[self._moving_slots].T
        free = ca.SX.sym("P", 2 * (N - 1))
        X = ca.horzcat(p0, ca.reshape(free, 2, N - 1), p_end)
        step = X[:, 1:] - X[:, :-1]
        # A standing interval has length 0 exactly: its speed is 0 with derivatives
        # 0 (not the 0/0 of |d| at d = 0).
        speed = ca.sqrt(ca.sum1(step * step) + (1 - moving)) * moving / h
        mid = 0.5 * (X[:, :-1] + X[:, 1:])

        def margins(P, cols):  # g (m, n) at positions P (2, n), obstacles at ref columns
            return prob.margins_along(P, ref[2:, cols], d)

        g_mid = margins(mid, slice(1, 2 * N, 2)) if m else ca.SX(0, N)
        g_node = margins(X[:, 1:], slice(2, 2 * N + 1, 2)) if m else ca.SX(0, N)
        controls = ca.vertcat(speed, ca.SX.zeros(1, N))  # heading does not enter the cost
        cost = h * ca.sum2(prob.stage_cost_lifted.map(N)(
            mid, controls, ref[0:2, 1::2], g_mid, ca.repmat(w, 1, N)))
        # The domain: positive iff every simple bound of the lifted NLP holds strictly.
        room = ca.vertcat(ca.vec(SIGMA_MAX * w[2] - speed), ca.vec(g_mid - eps),
                          ca.vec(g_node - eps))
        domain = ca.mmin(room)
        hess, grad = ca.hessian(cost, free)
        lower = ca.tril(hess)
        sp = lower.sparsity()
        rows, cols = np.array(sp.row()), np.array(sp.get_col())
        if np.any(rows - cols > 3):
            raise AssertionError("Hessian is not block tridiagonal")  # a modelling slip
        n = 2 * (N - 1)
        # Flat indices into LAPACK's lower band storage ab[i - j, j] = H[i, j].
        self._band_index = (rows - cols) * n + cols
        self._n_free = n
        opts = {"cse": False}
        self._fgh = ca.Function("newton_fgh", [free, par], [ca.vertcat(
            cost, domain, grad, ca.vertcat(*lower.nonzeros()))], opts)
        self._f = ca.Function("newton_f", [free, par], [ca.vertcat(cost, domain)], opts)
        # KKT multipliers of the dynamics p_k+1 - p_k - h f(u_k) = 0 of the lifted
        # NLP (CasADi's sign, L = J + lam^T g): stationarity in (v_k, theta_k) gives
        # lam_k = dl_k/dv e_theta + (h/2) grad_mid l_k, l_k the integrand of interval k.
        mid_s, speed_s = ca.SX.sym("mid", 2, N), ca.SX.sym("v", 1, N)
        integrand = ca.sum2(prob.stage_cost_lifted.map(N)(
            mid_s, ca.vertcat(speed_s, ca.SX.zeros(1, N)), ref[0:2, 1::2],
            margins(mid_s, slice(1, 2 * N, 2)) if m else ca.SX(0, N), ca.repmat(w, 1, N)))
        dl_dmid = ca.reshape(ca.gradient(integrand, ca.vec(mid_s)), 2, N)
        dl_dv = ca.reshape(ca.gradient(integrand, ca.vec(speed_s)), 1, N)
        heading = step / ca.repmat(ca.fmax(speed * h, 1e-300), 2, 1)
        lam = ca.repmat(dl_dv, 2, 1) * heading + 0.5 * h * dl_dmid
        lam = ca.substitute(lam, ca.vertcat(ca.vec(mid_s), ca.vec(speed_s)),
                            ca.vertcat(ca.vec(mid), ca.vec(speed)))
        dl_dmid = ca.substitute(dl_dmid, ca.vertcat(ca.vec(mid_s), ca.vec(speed_s)),
                                ca.vertcat(ca.vec(mid), ca.vec(speed)))
        self._solution = ca.Function("newton_solution", [free, par], [
            ca.vertcat(ca.vec(g_mid), ca.vec(lam), ca.vec(dl_dmid))], opts)
        self.n_constraints = 0
        # Zero-copy evaluation: the functions read and write these arrays in place
        # (a plain call converts every argument, ~150 us here; this is ~20-70 us).
        self._x, self._trial = np.zeros(n), np.zeros(n)
        self._par = np.zeros(par.numel())
        self._out = np.zeros(self._fgh.nnz_out(0))
        self._out_f = np.zeros(2)
        self._band = np.zeros((4, n))
        self._out_solution = np.zeros((m + 4) * N)
        self._lock = threading.Lock()
        self._groups = None
        self._use((self._fgh, self._f, self._solution))
        self.compiled = False
        self._seconds_solving = 0.0
        self._jit_after_s = JIT_AFTER * COMPILE_S_PER_INSTRUCTION * sum(
            f.n_instructions() for f in self._functions)
        self._key = _cache_key(m, N, eps)
        ready = jit.load(self._functions, self._key)
        if ready:
            self._adopt(ready)
        self.build_time_s = time.perf_counter() - t_build

    @property
    def _functions(self) -> tuple:
        return (self._fgh, self._f, self._solution)

    def _use(self, functions) -> None:
        """Bind the evaluators to ``(fgh, f, solution)`` (virtual machine or compiled)."""
        fgh, f, solution = functions
        self._eval_fgh = _bind(fgh, (self._x, self._par), self._out)
        self._eval_f = _bind(f, (self._trial, self._par), self._out_f)
        self._eval_solution = _bind(solution, (self._x, self._par), self._out_solution)

    def _adopt(self, compiled: dict) -> None:
        with self._lock:
            self._use(tuple(compiled[f.name()] for f in self._functions))
            self.compiled = True

    def compile(self, *, wait: bool = True) -> bool:
        """Switch to compiled functions (:mod:`pursuit_ocp.jit`), building them if needed.

        Solvers compile themselves in the background once they have spent
        :data:`JIT_AFTER` of the expected compile time solving; call this to
        do it now.

        Parameters
        ----------
        wait : bool
            Block until compiled (True), or compile in the background.

        Returns
        -------
        bool
            Whether compiled functions are in use now.
        """
        if not self.compiled:
            ready = jit.compiled(self._functions, self._key, wait=wait,
                                 on_ready=None if wait else self._adopt)
            if ready:
                self._adopt(ready)
        return self.compiled

    def reference(self, data: ProblemData) -> np.ndarray:
        """Target and obstacle positions on the half-grid, shape (2(1+m), 2N+1), m."""
        return reference_samples(data, self.nodes)

    def _parameters(self, data: ProblemData, ref: np.ndarray) -> np.ndarray:
        h = (data.t_final - data.t0) / self.nodes
        return np.concatenate([data.start, ref[0:2, -1], [h], data.weights, data.margins,
                               ref.ravel(order="F"), np.ones(self.nodes)])

    def solve(self, data: ProblemData, X0: np.ndarray, V0: np.ndarray | None = None,
              Theta0: np.ndarray | None = None, *, reference: np.ndarray | None = None,
              lam_g: np.ndarray | None = None) -> RawSolution:
        """Solve from the node positions of a guess.

        Parameters
        ----------
        data : ProblemData
            Must have ``n_obstacles == self.n_obstacles``.
        X0 : ndarray, shape (2, N+1)
            Position guess, m; its end points are replaced by the start and
            the target at ``t_final``. The controls of a guess are its
            segments, so ``V0`` and ``Theta0`` are accepted and not needed;
            nor is ``lam_g`` (there are no constraint multipliers to warm).
        reference : ndarray, optional
            Precomputed :meth:`reference`.

        Returns
        -------
        RawSolution
            ``success`` False, with the reason in ``status``, when the guess
            is outside the domain, a segment comes to a standstill, the line
            search stalls or ``max_iter`` is reached.
        """
        m, N = self.n_obstacles, self.nodes
        if data.n_obstacles != m:
            raise ValueError(f"data has {data.n_obstacles} obstacles, this solver {m}")
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (2, N + 1):
            raise ValueError(f"X0 must have shape (2, {N + 1}), got {X0.shape}")
        ref = self.reference(data) if reference is None else reference
        with self._lock:
            t_start = time.perf_counter()
            self._par[:] = self._parameters(data, ref)
            self._v_true = data.v_max       # the continuation raises the barrier in _par
            X, standing, status, converged, it = self._active_set(X0, data, ref)
            self._x[:] = X[:, 1:-1].ravel(order="F")
            if not converged:     # report cost and the rest at the returned point
                self._set_standing(standing)
                self._eval_fgh()
            cost = self._out[0]
            self._eval_solution()
            # Copies: the buffers are overwritten by the next solve.
            S = self._out_solution[:m * N].reshape(m, N, order="F").copy()
            lam = self._out_solution[m * N:(m + 2) * N].reshape(2, N, order="F").copy()
            dl_dmid = self._out_solution[(m + 2) * N:].reshape(2, N, order="F")
            if standing.any():
                lam = standing_multipliers(lam, dl_dmid, standing, self._par[4])
            elapsed = time.perf_counter() - t_start
        self._seconds_solving += elapsed
        if not self.compiled and self._seconds_solving >= self._jit_after_s:
            self._seconds_solving = -np.inf      # ask once
            self.compile(wait=False)
        dX = X[:, 1:] - X[:, :-1]
        V = np.hypot(dX[0], dX[1]) / ((data.t_final - data.t0) / N)
        if standing.any():
            V[standing] = 0.0
        return RawSolution(
            X=X, V=V, Theta=headings(dX, standing), S=S, cost=float(cost), lam_dyn=lam,
            lam_g=np.zeros(0), status=status, success=converged, iterations=it,
            solve_time_s=elapsed, solver=self.solver)

    def _active_set(self, X0: np.ndarray, data: ProblemData, ref: np.ndarray):
        """Newton's method with the standing intervals as an active set.

        Intervals of zero length in the guess stand still; an interval that a
        damped search drives towards a standstill (:data:`STANDSTILL`) is made
        to stand; at a minimum with the standing ones fixed, one that would
        rather move — splitting its nodes lowers the rest of the cost faster
        than its velocity barrier rises, ``|dJ/d split| > w_v / v_max`` — is
        released. Returns the nodes ``X`` (2, N+1), the standing intervals,
        the status, whether it converged and the Newton steps taken.
        """
        N = self.nodes
        X = np.array(X0, dtype=float)
        X[:, 0], X[:, -1] = data.start, ref[0:2, -1]
        unit = self._par[4] * data.v_max                    # h v_max, m
        step = X[:, 1:] - X[:, :-1]
        standing = step[0] ** 2 + step[1] ** 2 < (STANDSTILL * unit) ** 2
        X = merged(X, standing)
        total = 0
        for _ in range(ACTIVE_SET_CHANGES + 1):
            self._set_standing(standing)
            budget = self.max_iter - total       # all rounds share one iteration limit
            P, status, converged, it = self._iterate(X[:, 1:-1].ravel(order="F"),
                                                     max_iter=budget)
            if status == "guess outside the domain":
                P, status, converged, it = self._enter(X, data, ref, budget)
            total += it
            X = np.column_stack([X[:, 0], P.reshape(2, N - 1, order="F"), X[:, -1]])
            if total >= self.max_iter and not converged:
                return X, standing, status, False, total
            if status == "standstill coming":
                speed = np.hypot(*np.diff(X, axis=1)) / unit
                more = standing | (speed < STANDSTILL)
                if not (more & ~standing).any():
                    return X, standing, "standstill coming, nothing to stop", False, total
                standing = more
                X = merged(X, standing)
                continue
            if not converged:
                return X, standing, status, False, total
            release = releases(self._out[2:2 + P.size], standing, data.w_v / data.v_max)
            if not release:
                return X, standing, status, True, total
            before = standing.copy()      # each split measured on the round's runs
            for k, direction in release:
                X = split(X, before, k, direction * SPLIT * unit)
                standing[k] = False
        return X, standing, "active set did not settle", False, total

    def _set_standing(self, standing: np.ndarray) -> None:
        self._par[self._moving_slots] = ~standing
        self._groups = Grouping(standing) if standing.any() else None

    def _enter(self, X0: np.ndarray, data: ProblemData, ref: np.ndarray, budget: int
               ) -> tuple[np.ndarray, str, bool, int]:
        """Solve from a guess outside the domain, by continuation in the bounds.

        Every margin is shrunk below the path's clearance of that obstacle
        (nodes and midpoints) and the velocity barrier raised above its
        fastest interval; the problem is solved loosely, and the bounds are
        moved back towards the true ones (each round by :data:`MARGIN_GROWTH`
        of the room the new path leaves) until they are the true ones. The
        path deforms continuously, so it stays in the homotopy class of the
        guess. A guess crawling slower than :data:`GUESS_SPEEDS` somewhere is
        not taken (near the kink of a standstill).
        """
        m, N = self.n_obstacles, self.nodes
        X = np.array(X0, dtype=float)
        X[:, 0], X[:, -1] = data.start, ref[0:2, -1]
        h = (data.t_final - data.t0) / N
        moving = self._par[self._moving_slots] > 0.5

        def fastest(Y):  # m/s, over the moving intervals
            speed = np.hypot(*np.diff(Y, axis=1))[moving] / h
            return float(speed.max()) if speed.size else 0.0

        speed = np.hypot(*np.diff(X, axis=1))[moving] / h / data.v_max
        if speed.size and speed.min() < GUESS_SPEEDS[0]:
            return X0[:, 1:-1].ravel(order="F"), "guess outside the domain", False, 0
        obstacles = ref[2:].reshape(m, 2, 2 * N + 1)
        floor = 2 * self.safety_epsilon

        def nodes(P):
            return np.column_stack([data.start, P.reshape(2, N - 1, order="F"), ref[0:2, -1]])

        def clearance(Y):  # (m,) squared distance to each obstacle, nodes 1..N and midpoints
            pts = np.empty((2, 2 * N + 1))
            pts[:, 0::2], pts[:, 1::2] = Y, 0.5 * (Y[:, :-1] + Y[:, 1:])
            return np.min(np.sum((pts[None, :, 1:] - obstacles[:, :, 1:]) ** 2, axis=1), axis=1)

        P = X[:, 1:-1].ravel(order="F")
        true_sq, v_true = data.margins ** 2, data.v_max
        margin_sq = np.minimum(true_sq, clearance(X) - floor)
        v_cur = max(v_true, fastest(X) / GUESS_SPEEDS[1])
        if np.any(margin_sq < 0) or not np.all(np.isfinite(margin_sq)):
            return P, "guess outside the domain", False, 0
        total = 0
        for _ in range(MARGIN_ROUNDS):
            done = bool(np.all(margin_sq >= true_sq)) and v_cur <= v_true
            self._par[self._margin_slots] = np.sqrt(np.minimum(margin_sq, true_sq))
            self._par[self._v_max_slot] = v_cur
            P, status, converged, it = self._iterate(
                P, tolerance=None if done else 1.0, max_iter=budget - total)
            total += it
            if done or not converged or total >= budget:
                break
            Y = nodes(P)
            gap = clearance(Y) - floor - margin_sq
            margin_sq = np.minimum(true_sq, margin_sq + MARGIN_GROWTH * np.maximum(gap, 0.0))
            v_next = max(v_true, v_cur - MARGIN_GROWTH * (v_cur - fastest(Y) / SIGMA_MAX))
            if v_next > v_true and v_next > (1 - MIN_SPEED_DROP) * v_cur:
                status = "the barrier continuation stalls"    # the path will not slow down
                break
            v_cur = v_next
        self._par[self._margin_slots] = data.margins
        self._par[self._v_max_slot] = v_true
        if done or not converged or status.startswith("the barrier"):
            return P, status, converged and done, total
        return P, ("max_iter" if total >= budget else "continuation did not finish"), False, total

    def _iterate(self, P: np.ndarray, *, tolerance: float | None = None,
                 max_iter: int | None = None) -> tuple[np.ndarray, str, bool, int]:
        """Damped Newton from interior nodes ``P``; ``self._par`` holds the instance.

        ``tolerance`` and ``max_iter`` default to the solver's; a standstill
        coming (a segment slower than :data:`STANDSTILL` of v_max taking
        damped steps three times running) ends it early.

        Returns the last iterate, the status, whether it converged and the
        number of steps taken; ``self._out`` holds ``(J, domain, g, H)`` there.
        """
        tolerance = self.tolerance if tolerance is None else tolerance
        max_iter = self.max_iter if max_iter is None else max_iter
        x, trial, out, n = self._x, self._trial, self._out, P.size
        flat = self._band.reshape(-1)
        x[:] = P
        self._eval_fgh()
        if not (out[1] > 0 and np.isfinite(out[0])):
            return x.copy(), "guess outside the domain", False, 0
        groups = self._groups
        if groups is not None and groups.n_groups == 0:    # every node tied to an end
            if groups.standing.all():                        # p_0 = p_N: not this path's case
                return x.copy(), "every interval standing", False, 0
            return x.copy(), "converged", True, 0            # nothing free; releases decide
        shift, damped, pinned = 0.0, 0, 0
        start_room = out[1]
        for it in range(max_iter + 1):
            cost, grad = out[0], out[2:2 + n].copy()
            if not np.isfinite(out.sum()):   # a NaN or inf: e.g. a moving interval of length 0
                return x.copy(), "derivatives not finite", False, it
            self._band.fill(0.0)
            flat[self._band_index] = out[2 + n:]
            band = self._band
            if groups is not None:    # standing intervals: the merged nodes' variables
                band, grad = groups.reduce_band(band), groups.reduce(grad)
            factor, info = dpbtrf(band, lower=1)
            if info != 0:  # indefinite: a Levenberg shift, from a tenth of the last one
                scale = max(float(np.abs(band[0]).mean()), 1e-12)
                shift = max(0.1 * shift, 1e-6 * scale)
                while info != 0:
                    if shift > 1e12 * scale:
                        return x.copy(), "Hessian not positive definite", False, it
                    band[0] += shift
                    factor, info = dpbtrf(band, lower=1)
                    band[0] -= shift
                    if info != 0:
                        shift *= 10.0
            else:
                shift = 0.0
            direction, _ = dpbtrs(factor, grad, lower=1)
            direction *= -1.0
            decrement = -float(grad @ direction)
            if groups is not None:
                direction = groups.expand(direction)
            if shift == 0.0 and 0.5 * decrement <= 1e-3 * tolerance * max(1.0, abs(cost)) \
                    and np.abs(grad).max() <= tolerance:
                return x.copy(), "converged", True, it
            if it == max_iter:
                break
            # The full step is evaluated with derivatives (it is nearly always
            # taken); shorter ones with the cost alone.
            np.add(x, direction, out=trial)
            x[:], keep = trial, x.copy()
            self._eval_fgh()
            # Below J's rounding the cost cannot judge a step: Newton's model is exact there.
            negligible = 0.5 * decrement <= ROUNDING * max(1.0, abs(cost))
            if out[1] > 0 and (out[0] <= cost - ARMIJO * decrement or negligible):
                damped = 0
                continue
            if self._slowest(keep) < STANDSTILL:
                damped += 1
                if damped >= 3:
                    x[:] = keep
                    self._eval_fgh()
                    return x.copy(), "standstill coming", False, it
            alpha = 0.5
            while True:
                np.add(keep, alpha * direction, out=trial)
                self._eval_f()
                value, room = self._out_f
                if room > 0 and value <= cost - ARMIJO * alpha * decrement:
                    break
                alpha *= 0.5
                if alpha < MIN_STEP:
                    x[:] = keep
                    self._eval_fgh()
                    return x.copy(), "line search failed", False, it
            x[:] = trial
            self._eval_fgh()
            # Short steps that end next to a bound without a barrier (a node's margin):
            # the optimum has that bound active, which IPOPT handles.
            pinned = pinned + 1 if alpha < 1e-2 and room < PINNED * start_room else 0
            if pinned >= 3:
                return x.copy(), "a margin bound is active", False, it + 1
        return x.copy(), "max_iter", False, max_iter

    def _slowest(self, P: np.ndarray) -> float:
        """The slowest moving interval's speed through interior nodes ``P`` / v_max."""
        start, end, h, v_max = self._par[0:2], self._par[2:4], self._par[4], self._v_true
        Y = np.column_stack([start, P.reshape(2, -1, order="F"), end])
        speed = np.hypot(*np.diff(Y, axis=1))[self._par[self._moving_slots] > 0.5]
        return float(speed.min() / (h * v_max)) if speed.size else np.inf


def _cache_key(m: int, N: int, eps: float) -> str:
    """Digest of everything the built functions depend on (for the compiled cache)."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):   # the model and this solver
        if path.name in ("newton.py", "problem.py", "direct.py"):
            digest.update(path.read_bytes())
    digest.update(repr((jit.platform_tag(), m, N, float(eps))).encode())
    return f"newton-m{m}-N{N}-{digest.hexdigest()[:20]}"


def _bind(fn: ca.Function, args: tuple, result: np.ndarray):
    """``fn`` evaluated in place on ``args`` into ``result`` (CasADi's buffer API)."""
    buffer, evaluate = fn.buffer()
    for i, a in enumerate(args):
        buffer.set_arg(i, memoryview(a))
    buffer.set_res(0, memoryview(result))
    evaluate.buffer = buffer  # keep the buffer alive with its trigger
    return evaluate
