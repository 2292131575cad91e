"""The fast path: Newton's method on the transcription condensed to positions.

The direct transcription (:mod:`pursuit_ocp.solvers.transcription`) has controls
``(v_k, theta_k)`` constant on each interval, so interval k is the straight
segment from ``p_k`` to ``p_k+1`` and the controls *are* the segment:
``v_k = |p_k+1 - p_k| / h``, ``theta_k = atan2(...)``. Both end points are
fixed (start, and the interception constraint eq. (2)), so the same discrete
problem is an *unconstrained* minimisation over the interior nodes
``P = (p_1, ..., p_N-1)`` — the same objective (midpoint rule, the barriers
of :class:`~pursuit_ocp.model.problem.PursuitProblem`) at the same points, with the
simple bounds of the lifted formulation (``v <= SIGMA_MAX v_max``, see
:data:`~pursuit_ocp.solvers.base.SIGMA_MAX`; margins ``>= eps`` at midpoints and
nodes) kept as the domain of the line search.

Interval k's cost depends on ``p_k`` and ``p_k+1`` only, so the Hessian in
``P`` is block tridiagonal (2x2 blocks): a symmetric band of half-width 3; the
turn term (``solver.turn_rate``) couples consecutive intervals, three nodes, and
makes it block pentadiagonal (half-width 5), still O(N).
Each Newton step is one banded Cholesky factorisation, O(N) in time and
memory; a failed factorisation (the margin barriers are concave along the
obstacle) is repaired by a Levenberg shift, and the step is damped by an
Armijo backtracking that never leaves the domain. At the solution the
Hessian is positive definite unshifted: a strict local minimum of the same
NLP IPOPT solves, whose KKT multipliers follow in closed form.

Standing still (``v_k = 0``, the bound ``v >= 0`` of the control
formulation active) is a kink of ``|p_k+1 - p_k|``; it is handled as an
active set (:mod:`pursuit_ocp.solvers.active_set`;
:mod:`pursuit_ocp.solvers.standstill` merges the nodes of standing
intervals): an interval the search drives to a standstill is made to stand,
and one that would rather move is released
(:func:`~pursuit_ocp.solvers.standstill.releases`, the subgradient test of the kink).
A guess outside the domain (through an obstacle, faster than the barrier) is
entered by continuation in the margins and the velocity barrier
(:func:`~pursuit_ocp.solvers.continuation.enter_domain`).
The CasADi functions it evaluates are built by
:class:`~pursuit_ocp.solvers.condensed.CondensedFunctions`; the iteration
itself is :func:`~pursuit_ocp.solvers.damped_newton.damped_newton`.

With hard margins the nodes' margins are bounds without a barrier; an optimum
may press a node on one. They are a second active set
(:mod:`pursuit_ocp.solvers.node_margins`: an exact cut where a step meets a
bound, a range-space KKT step on the banded factor while bounds are active,
release by multiplier sign).

What it cannot do, it reports as non-convergence and the planner fails over
to IPOPT: guesses it cannot enter (crawling just above a standstill), and
searches that stall.
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import SolverError
from .base import RawSolution, reference_samples
from .active_set import solve_with_active_set
from .condensed import CondensedFunctions
from .damped_newton import damped_newton
from .node_margins import NodeMargins
from .standstill import Grouping, headings, standing_multipliers
from ..model.problem import ProblemData

__all__ = ["CondensedNewton"]

#: A solver compiles its functions in the background (:mod:`pursuit_ocp.solvers.jit`;
#: once per machine, ~10x faster evaluation after) once it has spent this
#: fraction of the expected compile time solving ...
JIT_AFTER = 0.1
#: ... which is about this many seconds per instruction of its functions (gcc -O1 here).
COMPILE_S_PER_INSTRUCTION = 2e-4
#: How many standing sets (their :class:`Grouping`) a solver keeps for reuse.
_GROUPINGS_KEPT = 64


class CondensedNewton:
    """A built Newton solver for ``n_obstacles`` obstacles and ``nodes`` intervals.

    Same constructor arguments and :meth:`solve` signature as
    :class:`~pursuit_ocp.solvers.transcription.DirectTranscription`, so the planner can use
    either; ``solver`` is ``'newton'``.

    Parameters
    ----------
    n_obstacles : int
        m.
    nodes : int
        N >= 2, the number of intervals.
    safety_epsilon : float
        ε of the margin bounds, m^2.
    hard_margins : bool, optional
        False: barrier-only, the nodes' margins are not part of the domain
        (``solver.margin_constraints: barrier-only``, the paper's formulation).
    tolerance : float
        Convergence tolerance: stop when the gradient's largest entry is
        below it (as IPOPT's dual infeasibility) and the Newton decrement
        ``g^T H^-1 g / 2`` (the predicted cost reduction) below
        ``1e-3 * tolerance * max(1, |J|)``, with H positive definite unshifted;
        or when two decrements running are below J's rounding
        (:data:`~pursuit_ocp.solvers.damped_newton.ROUNDING`): the gradient left is
        rounding that no step reduces (stiff terms such as a turn barrier near its limit).
    max_iter : int
        Iteration limit.
    turn : bool, optional
        With the turn term of :attr:`~pursuit_ocp.model.problem.ProblemData.turn`
        (its limits are parameters; the Hessian is block pentadiagonal).
    """

    solver = "newton"

    def __init__(
        self,
        n_obstacles: int,
        nodes: int,
        *,
        safety_epsilon: float = 1e-4,
        tolerance: float = 1e-8,
        max_iter: int = 80,
        hard_margins: bool = True,
        turn: bool = False,
    ):
        if nodes < 2:
            raise SolverError(f"nodes must be >= 2, got {nodes}")
        t_build = time.perf_counter()
        self.n_obstacles = m = n_obstacles
        self.nodes = N = nodes
        self.safety_epsilon = eps = safety_epsilon
        self.tolerance = tolerance
        self.max_iter = max_iter
        self.hard_margins, self.turn = hard_margins, turn
        fns = self._fns = CondensedFunctions(m, N, eps, hard_margins, turn)
        self.n_constraints = 0
        # The buffers the functions work in, in place (see CondensedFunctions).
        self._x, self._trial, self._par = fns.x, fns.trial, fns.par
        self._out, self._out_f, self._band = fns.out, fns.out_f, fns.band
        self._groups: Grouping | None = None
        # The standing sets met before, by pattern: a search's starts and rounds meet the
        # same few again, and a Grouping (with its reduction plan) costs ~0.3 ms to make.
        self._groupings: dict[bytes, Grouping] = {}
        # The node margin bounds as an active set (hard margins only: else no bounds).
        self._margins = NodeMargins(fns, m, N, eps) if hard_margins and m else None
        self._seconds_solving = 0.0
        self._jit_after_s = (
            JIT_AFTER * COMPILE_S_PER_INSTRUCTION * sum(f.n_instructions() for f in fns.functions)
        )
        self.build_time_s = time.perf_counter() - t_build

    @property
    def compiled(self) -> bool:
        """Whether compiled functions (:mod:`pursuit_ocp.solvers.jit`) are in use."""
        return self._fns.compiled

    def compile(self, *, wait: bool = True) -> bool:
        """Switch to compiled functions (:mod:`pursuit_ocp.solvers.jit`), building them if needed.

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
        return self._fns.compile(wait=wait)

    def reference(self, data: ProblemData) -> np.ndarray:
        """Target and obstacle positions on the half-grid, shape (2(1+m), 2N+1), m."""
        return reference_samples(data, self.nodes)

    def objective(
        self, data: ProblemData, X: np.ndarray, standing: np.ndarray | None = None
    ) -> tuple[float, float]:
        """The condensed objective at node positions ``X``, as the line search sees it.

        Parameters
        ----------
        data : ProblemData
        X : ndarray, shape (2, N+1)
            Node positions, m; only the interior nodes 1..N-1 are read (the end
            points are the start and the target at ``t_final``).
        standing : ndarray of bool, shape (N,), optional
            Intervals held at a standstill (length 0, speed 0); default none.

        Returns
        -------
        cost : float
            J of the transcription (midpoint rule), the same value :meth:`solve` reports.
        room : float
            Positive iff every simple bound holds strictly at ``X`` (speeds below
            ``SIGMA_MAX v_max``, margins above ε): ``cost`` is meaningful only then.
        """
        with self._fns.lock:
            self._load(data, X, standing)
            self._trial[:] = self._x
            self._fns.eval_f()
            return float(self._out_f[0]), float(self._out_f[1])

    def gradient(
        self, data: ProblemData, X: np.ndarray, standing: np.ndarray | None = None
    ) -> np.ndarray:
        """dJ/dP of :meth:`objective` at the interior nodes of ``X`` (arguments as there).

        Returns
        -------
        ndarray, shape (2(N-1),)
            The gradient in ``P = (x_1, y_1, ..., x_N-1, y_N-1)``, cost units per m.
        """
        with self._fns.lock:
            self._load(data, X, standing)
            self._fns.eval_fgh()
            return self._out[2 : 2 + self._fns.n_free].copy()

    def _load(self, data: ProblemData, X: np.ndarray, standing: np.ndarray | None) -> None:
        """Put an instance, a standing set and interior nodes into the buffers."""
        if data.n_obstacles != self.n_obstacles:
            raise SolverError(
                f"data has {data.n_obstacles} obstacles, this solver {self.n_obstacles}"
            )
        X = np.asarray(X, dtype=float)
        if X.shape != (2, self.nodes + 1):
            raise SolverError(f"X must have shape (2, {self.nodes + 1}), got {X.shape}")
        self._par[:] = self._fns.parameters(data, self.reference(data))
        self._set_standing(
            np.zeros(self.nodes, dtype=bool)
            if standing is None
            else np.asarray(standing, dtype=bool)
        )
        self._x[:] = X[:, 1:-1].ravel(order="F")

    def solve(
        self,
        data: ProblemData,
        X0: np.ndarray,
        V0: np.ndarray | None = None,
        Theta0: np.ndarray | None = None,
        *,
        reference: np.ndarray | None = None,
        lam_g: np.ndarray | None = None,
        max_iter: int | None = None,
        max_units: float | None = None,
    ) -> RawSolution:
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
        max_iter : int, optional
            This solve's limit on Newton steps (default: the solver's ``max_iter``).
        max_units : float, optional
            This solve's limit on work units (:class:`~pursuit_ocp.solvers.work.Evaluations`:
            every evaluation, line-search trial point and factorisation counted; default
            none): the iteration stops, status ``'work limit'``, once it is spent.

        Returns
        -------
        RawSolution
            ``success`` False, with the reason in ``status``, when the guess
            is outside the domain, a segment comes to a standstill, the line
            search stalls, ``max_iter`` is reached or ``max_units`` is spent;
            ``evaluations`` says what it evaluated.
        """
        m, N = self.n_obstacles, self.nodes
        if data.n_obstacles != m:
            raise SolverError(f"data has {data.n_obstacles} obstacles, this solver {m}")
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (2, N + 1):
            raise SolverError(f"X0 must have shape (2, {N + 1}), got {X0.shape}")
        ref = self.reference(data) if reference is None else reference
        with self._fns.lock:
            t_start = time.perf_counter()
            work = self._fns.evaluations
            work.reset(np.inf if max_units is None else max_units)
            self._par[:] = self._fns.parameters(data, ref)
            self._v_true = data.v_max  # the continuation raises the barrier in _par
            if self._margins is not None:
                self._margins.reset()
            X, standing, status, converged, it = self._active_set(X0, data, ref, max_iter)
            self._x[:] = X[:, 1:-1].ravel(order="F")
            if not converged:  # report cost and the rest at the returned point
                self._set_standing(standing)
                self._fns.eval_fgh()
                if work.exhausted():
                    status = "work limit"  # whatever gave up last, the limit ended it
            cost, interior = self._out[0], bool(self._out[1] > 0 and np.isfinite(self._out[0]))
            S, lam = self._read_solution(standing)
            evaluations = {**work.counts(), **work.priced(), "units": work.units()}
            elapsed = time.perf_counter() - t_start
        self._count_solving(elapsed)
        dX = X[:, 1:] - X[:, :-1]
        V = np.hypot(dX[0], dX[1]) / ((data.t_final - data.t0) / N)
        if standing.any():
            V[standing] = 0.0
        return RawSolution(
            X=X,
            V=V,
            Theta=headings(dX, standing),
            S=S,
            cost=float(cost),
            lam_dyn=lam,
            lam_g=np.zeros(0),
            status=status,
            success=converged,
            iterations=it,
            solve_time_s=elapsed,
            solver=self.solver,
            evaluations=evaluations,
            interior=interior,
        )

    def _read_solution(self, standing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The lifted margins S (m, N) m^2 and the dynamics' multipliers (2, N) at ``_x``
        (copies: the buffers are overwritten by the next solve)."""
        m, N = self.n_obstacles, self.nodes
        self._fns.eval_solution()
        S = self._fns.out_solution[: m * N].reshape(m, N, order="F").copy()
        lam = self._fns.out_solution[m * N : (m + 2) * N].reshape(2, N, order="F").copy()
        dl_dmid = self._fns.out_solution[(m + 2) * N :].reshape(2, N, order="F")
        if standing.any():
            lam = standing_multipliers(lam, dl_dmid, standing, self._par[4])
        return S, lam

    def _count_solving(self, elapsed: float) -> None:
        """Add a solve's ``elapsed`` s; ask for compiled functions once enough was spent."""
        self._seconds_solving += elapsed
        if not self.compiled and self._seconds_solving >= self._jit_after_s:
            self._seconds_solving = -np.inf  # ask once
            self.compile(wait=False)

    def _active_set(
        self, X0: np.ndarray, data: ProblemData, ref: np.ndarray, max_iter: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, str, bool, int]:
        """:func:`~pursuit_ocp.solvers.active_set.solve_with_active_set` with this solver's
        iteration, buffers and limits, from the guess ``X0``."""
        return solve_with_active_set(
            self._iterate,
            self._set_standing,
            self._fns,
            X0,
            data,
            ref,
            self.max_iter if max_iter is None else max_iter,
            self.safety_epsilon,
        )

    def _set_standing(self, standing: np.ndarray) -> None:
        self._par[self._fns.moving_slots] = ~standing
        if not standing.any():
            self._groups = None
            return
        key = np.asarray(standing, dtype=bool).tobytes()
        groups = self._groupings.get(key)
        if groups is None:
            if len(self._groupings) >= _GROUPINGS_KEPT:
                self._groupings.clear()
            groups = self._groupings[key] = Grouping(standing.copy())
        self._groups = groups

    def _iterate(
        self, P: np.ndarray, *, tolerance: float | None = None, max_iter: int | None = None
    ) -> tuple[np.ndarray, str, bool, int]:
        """:func:`~pursuit_ocp.solvers.damped_newton.damped_newton` from interior nodes ``P``.

        ``tolerance`` and ``max_iter`` default to the solver's; ``self._par`` holds the
        instance, and ``self._out`` holds ``(J, domain, g, H)`` at the returned iterate.
        """
        tolerance = self.tolerance if tolerance is None else tolerance
        max_iter = self.max_iter if max_iter is None else max_iter
        return damped_newton(
            self._fns, self._groups, P, tolerance, max_iter, self._v_true, self._margins
        )
