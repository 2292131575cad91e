"""Planning with the direct method: a multi-start search that keeps the best optimum.

:func:`plan_direct` solves one :class:`~pursuit_ocp.model.problem.ProblemData` from
every guess of :func:`~pursuit_ocp.planning.initial.homotopy_guesses` (or from a given
warm start), groups the converged solutions into distinct local optima and
returns the cheapest as a :class:`~pursuit_ocp.solvers.base.DirectPlan`.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from ..errors import SolverError
from ..solvers.backends import AUTO_BACKEND, BACKENDS, get_transcription
from ..solvers.base import DirectPlan, RawSolution
from .budget import Budget
from .initial import Guess, guess_from_path, homotopy_guesses
from .starts import solve_starts
from ..model.problem import ProblemData
from ..model.solution import SolverStats, Trajectory

__all__ = ["plan_direct", "trajectory_from_raw", "distinct_optima"]


def trajectory_from_raw(raw: RawSolution, data: ProblemData) -> Trajectory:
    """The plan of one NLP solution on its node grid (N+1 samples).

    Controls are piecewise constant: ``v[k]`` holds on ``[t_k, t_k+1)`` and
    the last sample repeats the last interval's value.
    """
    N = raw.V.size
    t = np.linspace(data.t0, data.t_final, N + 1)
    return Trajectory(
        t=t,
        x=raw.X[0],
        y=raw.X[1],
        v=np.append(raw.V, raw.V[-1]),
        theta=np.append(raw.Theta, raw.Theta[-1]),
        piecewise_constant_controls=True,
    )


def distinct_optima(
    solutions: list[RawSolution], *, cost_rtol: float = 1e-4, position_atol: float = 5e-2
) -> list[RawSolution]:
    """Converged solutions with duplicates removed, cheapest first.

    Two solutions are the same optimum when their costs agree to
    ``cost_rtol`` (relative, floored at 1) and their paths to ``position_atol`` m.
    """
    kept: list[RawSolution] = []
    for sol in sorted((s for s in solutions if s.success), key=lambda s: s.cost):
        same = any(
            abs(sol.cost - k.cost) <= cost_rtol * max(1.0, abs(k.cost))
            and np.max(np.abs(sol.X - k.X)) <= position_atol
            for k in kept
        )
        if not same:
            kept.append(sol)
    return kept


#: The status of a search that made no solve at full resolution (a deadline during the
#: coarse search).
NO_FINE_START = "no start at full resolution"
#: Intervals of the coarse grid the multi-start search classifies on.
COARSE_NODES = 12
#: Coarse optima within this relative cost window of the best are refined ...
REFINE_WINDOW = 0.05
#: ... at most this many.
MAX_REFINED = 3
#: Under a budget, the coarse search may spend at most this share of what remains: the
#: rest is the refinement's, without which no coarse optimum becomes a plan.
COARSE_SHARE = 0.5


def plan_direct(
    data: ProblemData,
    *,
    nodes: int = 50,
    max_starts: int = 24,
    safety_epsilon: float = 1e-4,
    tolerance: float = 1e-8,
    backend: str = "auto",
    initial_guesses: tuple[Guess, ...] | None = None,
    hard_margins: bool = True,
    budget: Budget | None = None,
) -> DirectPlan:
    """Plan by direct transcription, searching the homotopy classes.

    Parameters
    ----------
    data : ProblemData
        The instance to solve.
    nodes : int
        N, the number of intervals.
    max_starts : int
        Most guesses tried when ``initial_guesses`` is not given.
    safety_epsilon, tolerance : float
        See :class:`~pursuit_ocp.solvers.transcription.DirectTranscription`.
    backend : {'auto', 'newton', 'ipopt', 'fatrop', 'sqp'}
        Solver ('auto': :data:`~pursuit_ocp.solvers.backends.AUTO_BACKEND`). A start
        that Newton's method does not converge from is solved by IPOPT, the reference
        solver; with the NLP back ends, when no start converges every start is tried
        again with IPOPT.
    initial_guesses : tuple of Guess, optional
        Solve from these only (e.g. a warm start from the previous plan)
        instead of the multi-start search.
    hard_margins : bool, optional
        False (``solver.margin_constraints: barrier-only``): every back end drops the
        node margin bounds and keeps the barriers.
    budget : Budget, optional
        A deadline (:mod:`pursuit_ocp.planning.budget`): the search is anytime; it
        launches no start once the budget is spent, caps each solve by what remains
        (Newton steps; IPOPT by an iteration callback) and returns the best plan so
        far. ``deadline`` then says how far it got (also in ``message``).

    Returns
    -------
    DirectPlan
        ``success`` is False when no start converged; ``trajectory`` is then
        the least-bad iterate, or None when every solve produced non-finite values.
        ``raw`` (the chosen :class:`~pursuit_ocp.solvers.base.RawSolution`),
        ``labels`` (of the guesses solved last), ``starts`` (every solve, coarse
        ones included, with its ``solver`` and ``failover``).

    Raises
    ------
    SolverError
        For ``nodes`` < 2, ``max_starts`` < 1 (or not integers), an unknown
        ``backend`` or an empty horizon.
    """
    _check_arguments(data, nodes, max_starts, backend)
    primary = AUTO_BACKEND if backend == "auto" else backend
    opts = dict(
        primary=primary,
        safety_epsilon=safety_epsilon,
        tolerance=tolerance,
        hard_margins=hard_margins,
        budget=budget,
    )
    guesses, raws, build_time, coarse_optima = _search(
        data, nodes, max_starts, initial_guesses, opts
    )
    return _direct_plan(data, guesses, raws, build_time, coarse_optima, nodes, opts)


def _direct_plan(
    data: ProblemData,
    guesses: list[Guess],
    raws: list[RawSolution],
    build_time: float,
    coarse_optima: list[RawSolution],
    nodes: int,
    opts: dict[str, Any],
) -> DirectPlan:
    """The :class:`~pursuit_ocp.solvers.base.DirectPlan` of the search's solves (see
    :func:`plan_direct`); ``raws`` gains the re-solve of :func:`_unstick` if it is kept."""
    best, optima, message, solve_time, iterations = _best_optimum(
        data, raws, nodes, coarse_optima, opts
    )
    deadline = opts["budget"].stopped if opts["budget"] is not None else ""
    if deadline:
        message += f"; {deadline}"
    if best is not None:
        status = best.status
    else:  # a full-resolution start's: a coarse start's "converged" would mislead
        fine = [r.status for r in raws if r.X.shape[1] == nodes + 1]
        status = fine[0] if fine else (NO_FINE_START if raws else "deadline")
    stats = SolverStats(
        name=best.solver if best else opts["primary"],
        status=status,
        iterations=iterations,
        solve_time_s=solve_time,
        build_time_s=build_time,
        n_starts=len(raws),
        n_local_optima=max(len(optima), len(coarse_optima)),
        local_optima_costs=tuple(o.cost for o in optima),
    )
    return DirectPlan(
        success=bool(optima),
        status=stats.status,
        message=message,
        method="direct",
        trajectory=trajectory_from_raw(best, data) if best else None,
        cost=best.cost if best else float("nan"),
        stats=stats,
        raw=best,
        labels=tuple(g.label for g in guesses),
        starts=tuple(raws),
        deadline=deadline,
        interior=bool(deadline and not optima and best is not None and best.interior),
    )


def _best_optimum(
    data: ProblemData,
    raws: list[RawSolution],
    nodes: int,
    coarse_optima: list[RawSolution],
    opts: dict[str, Any],
) -> tuple[RawSolution | None, list[RawSolution], str, float, int]:
    """The chosen solution of the search's solves: the cheapest distinct optimum on the
    fine grid (re-solved by :func:`_unstick`, appended to ``raws`` when that changes it),
    else the least-bad finite iterate (None if there is none).

    Returns the chosen solution, the distinct fine optima, the plan's message, and the
    total solve time (s) and iterations.
    """
    n_coarse = sum(r.X.shape[1] != nodes + 1 for r in raws)
    fine = [r for r in raws if r.X.shape[1] == nodes + 1]
    solve_time = sum(r.solve_time_s for r in raws)
    iterations = sum(max(r.iterations, 0) for r in raws)
    optima = distinct_optima(fine)
    best: RawSolution | None
    if optima:
        best = _unstick(
            optima[0],
            data,
            safety_epsilon=opts["safety_epsilon"],
            tolerance=opts["tolerance"],
            hard_margins=opts["hard_margins"],
            budget=opts["budget"],
        )
        if best is not optima[0]:
            raws.append(best)
            solve_time += best.solve_time_s
            iterations += max(best.iterations, 0)
        message = f"best of {len(optima)} local optima from {len(fine)} starts"
        if n_coarse:
            message = (
                f"{len(coarse_optima)} local optima from {n_coarse} starts on a "
                f"{COARSE_NODES}-interval grid; best {len(fine)} refined"
            )
    else:
        finite = [r for r in fine if np.all(np.isfinite(r.X)) and np.isfinite(r.cost)]
        if opts["budget"] is not None and opts["budget"].stopped:
            # at a deadline, a feasible iterate (DirectPlan.interior) before any other
            finite = [r for r in finite if r.interior] or finite
        best = min(finite, key=lambda r: r.cost) if finite else None
        message = (
            f"no start converged ({len(raws)} tried; statuses: "
            + ", ".join(sorted({r.status for r in raws}))
            + ")"
        )
    return best, optima, message, solve_time, iterations


def _check_arguments(data: ProblemData, nodes: object, max_starts: object, backend: str) -> None:
    """Raise :class:`~pursuit_ocp.errors.SolverError` naming a bad argument of plan_direct."""
    for name, value in (("nodes", nodes), ("max_starts", max_starts)):
        if not isinstance(value, (int, np.integer)) or value < (2 if name == "nodes" else 1):
            raise SolverError(f"{name} must be a positive integer, got {value!r}")
    if backend != "auto" and backend not in BACKENDS:
        raise SolverError(f"backend must be 'auto' or one of {list(BACKENDS)}, got {backend!r}")
    if not data.t_final > data.t0:
        raise SolverError(f"empty horizon: t0={data.t0} >= t_final={data.t_final}")


def _search(
    data: ProblemData,
    nodes: int,
    max_starts: int,
    initial_guesses: tuple[Guess, ...] | None,
    opts: dict[str, Any],
) -> tuple[list[Guess], list[RawSolution], float, list[RawSolution]]:
    """Every solve of the search: the warm start, or the homotopy guesses (classified on
    the coarse grid and refined when N is large enough). Returns the guesses solved last,
    every solve, the build time (s) and the distinct coarse optima."""
    coarse_optima: list[RawSolution] = []
    if initial_guesses:
        guesses = list(initial_guesses)
        raws, build_time = solve_starts(data, guesses, nodes, **opts)
    elif nodes >= 2 * COARSE_NODES:
        # Classify the homotopy classes cheaply on a coarse grid, then polish
        # the few cheapest at full resolution.
        budget = opts["budget"]
        # The coarse grid only classifies: its barriers alone (no node margin bounds,
        # whose active set and failovers cost half a cold plan), the refinement the
        # scenario's margins.
        coarse_opts = {**opts, "hard_margins": False}
        if budget is not None:
            share = max(COARSE_SHARE * budget.remaining_s(), 1e-12)
            coarse_opts["budget"] = budget.capped(share)
        coarse, build_time = solve_starts(
            data,
            homotopy_guesses(data, COARSE_NODES, max_starts=max_starts),
            COARSE_NODES,
            **coarse_opts,
            classify=True,
        )
        coarse_optima = distinct_optima(coarse)
        guesses = [
            _refined(o, data, nodes)
            for o in coarse_optima
            if o.cost
            <= coarse_optima[0].cost + REFINE_WINDOW * max(1.0, abs(coarse_optima[0].cost))
        ][:MAX_REFINED]
        raws, built = solve_starts(data, guesses, nodes, **opts)
        build_time += built
        raws = coarse + raws
        spent = budget is not None and budget.expired()
        if not spent and not any(r.success and r.X.shape[1] == nodes + 1 for r in raws):
            guesses = homotopy_guesses(data, nodes, max_starts=max_starts)
            more, built = solve_starts(data, guesses, nodes, **opts)
            raws, build_time = raws + more, build_time + built
    else:
        guesses = homotopy_guesses(data, nodes, max_starts=max_starts)
        raws, build_time = solve_starts(data, guesses, nodes, **opts)
    return guesses, raws, build_time, coarse_optima


def _unstick(
    raw: RawSolution, data: ProblemData, budget: Budget | None = None, **opts: Any
) -> RawSolution:
    """Re-solve once when the plan stands still on some interval.

    With controls (v >= 0, theta) a standing interval facing the wrong way is
    a KKT point (its heading has no gradient at v = 0), so a solver can stop
    there although turning and moving on is cheaper. Point every standing
    interval along the path's next motion and solve again; keep the result
    only if it is cheaper. Genuine waiting survives unchanged. Not with a spent ``budget``.
    """
    still = np.flatnonzero(raw.V < 1e-4 * data.v_max)
    if still.size == 0 or raw.solver == "newton":  # its standing intervals face ahead
        return raw
    if budget is not None and budget.expired():
        return raw
    X, Theta, V = raw.X, raw.Theta.copy(), raw.V.copy()
    for k in still:
        ahead = X[:, k + 1 :] - X[:, [k]]
        moving = np.flatnonzero(np.hypot(*ahead) > 1e-6)
        if moving.size:
            Theta[k] = np.arctan2(ahead[1, moving[0]], ahead[0, moving[0]])
        V[k] = 0.02 * data.v_max
    turn = data.turn is not None
    if budget is None:
        tr, _ = get_transcription(data.n_obstacles, raw.V.size, solver="ipopt", turn=turn, **opts)
        again = tr.solve(data, X, V, Theta)
    else:
        tr, built = get_transcription(
            data.n_obstacles, raw.V.size, solver="ipopt", interruptible=True, turn=turn, **opts
        )
        budget.credit(built)
        again = cast(Any, tr).solve(data, X, V, Theta, stop=budget.ipopt_stop())
        budget.charge_solve(again)
    better = again.success and again.cost < raw.cost - 1e-9 * max(1.0, abs(raw.cost))
    return again if better else raw


def _refined(coarse: RawSolution, data: ProblemData, nodes: int) -> Guess:
    """A coarse solution's path on the fine grid (exact: the path is a polyline)."""
    tau_c = np.linspace(0.0, 1.0, coarse.X.shape[1])
    tau = np.linspace(0.0, 1.0, nodes + 1)
    X = np.vstack([np.interp(tau, tau_c, coarse.X[j]) for j in range(2)])
    return guess_from_path(X, (data.t_final - data.t0) / nodes, "refined")
