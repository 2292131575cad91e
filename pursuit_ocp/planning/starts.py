"""Solving a batch of starts of the multi-start search, under an optional budget.

:func:`solve_starts` runs one solver over a list of
:class:`~pursuit_ocp.planning.initial.Guess` (Newton's method, failing over to IPOPT
start by start; or an NLP back end, failing over when no start converged) and is what
:func:`~pursuit_ocp.planning.multistart.plan_direct` calls for its coarse, refined and
full-grid batches. With a :class:`~pursuit_ocp.planning.budget.Budget` it is anytime:
it launches no start once the budget is spent (:func:`out_of_budget` records why).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence, cast

import numpy as np

from ..model.problem import ProblemData
from ..solvers.active_set import HELD
from ..solvers.backends import get_transcription
from ..solvers.base import DirectSolver, RawSolution
from ..solvers.newton import CondensedNewton
from .budget import BATCH_UNITS, GUESS_UNITS, Budget
from .homotopy import passing
from .initial import Guess

__all__ = ["solve_starts"]


def solve_starts(
    data: ProblemData,
    guesses: Sequence[Guess],
    nodes: int,
    *,
    primary: str,
    safety_epsilon: float,
    tolerance: float,
    hard_margins: bool = True,
    budget: Budget | None = None,
    classify: bool = False,
) -> tuple[list[RawSolution], float]:
    """Solve every guess with ``primary``, failing over to IPOPT.

    Newton's method fails over start by start (the IPOPT solve then carries the
    time of both and Newton's status in ``failover``); an NLP back end fails
    over when no start converged. With a ``budget`` the batch is anytime: no start is
    launched once it is spent, each solve is capped by what remains, and every start's
    Newton solve comes first (a few work units each, on the coarse grid a fraction of
    one a step) before any failover (tens to hundreds: an IPOPT failover of a class the
    problem leaves no room for runs to its iteration cap), so a budget is spent on the
    cheap chances first. A failover is then made only when what remains pays for a
    typical one (:meth:`~pursuit_ocp.planning.budget.Budget.affords_failover`; else
    skipped, counted), stopped at the budget's ``failover_cap`` iterations.

    Parameters
    ----------
    data : ProblemData
        The instance every start solves.
    guesses : sequence of Guess
        The starts, in the order they are launched (a budget may stop the batch early).
    nodes : int
        N of the transcription (the guesses' grid: ``X`` of shape (2, N+1), m).
    primary : {'newton', 'ipopt', 'fatrop', 'sqp'}
        The back end tried first.
    safety_epsilon : float
        ε of the margin bounds, m^2.
    tolerance : float
        The solvers' convergence tolerance.
    hard_margins : bool, optional
        False: no node margin bounds, the barriers only (``solver.margin_constraints``).
    budget : Budget, optional
        The deadline the batch is solved under (none: every start to its end).
    classify : bool, optional
        The batch only classifies (the coarse grid): without a budget a failed Newton
        start fails over only if no start reached its guess's class (:func:`_classified`).

    Returns
    -------
    raws : list of RawSolution
        One per launched start (a failover carries ``failover``), in launch order.
    build_time : float
        Seconds spent building transcriptions (outside every budget).
    """
    batch = _Batch(data, nodes, safety_epsilon, tolerance, hard_margins, budget)
    raws: list[RawSolution] = []
    if budget is not None:  # the guesses are built, the batch is set up: that is work too
        budget.charge(BATCH_UNITS + GUESS_UNITS * len(guesses), batches=1, guesses=len(guesses))
    if primary == "newton":
        newton = cast(CondensedNewton, batch.solver("newton"))  # what 'newton' builds
        ref = newton.reference(data)
        if budget is None and not classify:
            return [batch.newton_start(newton, g, ref) for g in guesses], batch.build_time
        if budget is None:
            return _classified(batch, newton, guesses, ref), batch.build_time
        tried: list[tuple[Guess, RawSolution]] = []
        for i, g in enumerate(guesses):
            units = budget.newton_units()
            if units < 1:
                _out_of_budget(budget, i, len(guesses))
                break
            tried.append((g, batch.newton_solve(newton, g, ref, units)))
        for g, raw in tried:
            if not raw.success and not budget.affords_failover():
                budget.charge(0.0, failovers_skipped=1)
            elif not raw.success:
                raw = batch.failover(g, raw, ref)
            raws.append(raw)
        return raws, batch.build_time
    for name in dict.fromkeys((primary, "ipopt")):
        tr = batch.solver(name)
        ref = tr.reference(data)
        for i, g in enumerate(guesses):
            if budget is not None and budget.expired():
                _out_of_budget(budget, i, len(guesses))
                break
            raws.append(batch.nlp_solve(tr, g, ref))
        if any(r.success for r in raws) or (budget is not None and budget.expired()):
            break
    return raws, batch.build_time


class _Batch:
    """What the starts of one :func:`solve_starts` call share: the instance, the
    transcription options, the budget and the build time spent (s)."""

    def __init__(
        self,
        data: ProblemData,
        nodes: int,
        safety_epsilon: float,
        tolerance: float,
        hard_margins: bool,
        budget: Budget | None,
    ):
        self.data, self.nodes, self.budget = data, nodes, budget
        self.safety_epsilon, self.tolerance = safety_epsilon, tolerance
        self.hard_margins = hard_margins
        self.build_time = 0.0

    def solver(self, name: str) -> DirectSolver:
        """The (cached) transcription of back end ``name``; its build is credited back."""
        tr, built = get_transcription(
            self.data.n_obstacles,
            self.nodes,
            solver=name,
            interruptible=self.budget is not None and name == "ipopt",
            turn=self.data.turn is not None,
            safety_epsilon=self.safety_epsilon,
            tolerance=self.tolerance,
            hard_margins=self.hard_margins,
        )
        self.build_time += built
        if self.budget is not None:
            self.budget.credit(built)  # building is outside every budget
        return tr

    def nlp_solve(
        self, tr: DirectSolver, g: Guess, ref: np.ndarray, failover: bool = False
    ) -> RawSolution:
        """One NLP solve from ``g``, stopped by the budget (a failover at its cap)."""
        data, budget = self.data, self.budget
        if budget is None:
            return tr.solve(data, g.X, g.V, g.Theta, reference=ref)
        cap = budget.failover_cap if failover else None
        kwargs = {"stop": budget.ipopt_stop(cap)} if tr.solver == "ipopt" else {}
        raw: RawSolution = cast(Any, tr).solve(data, g.X, g.V, g.Theta, reference=ref, **kwargs)
        budget.charge_solve(raw)
        return raw

    def newton_solve(
        self, newton: CondensedNewton, g: Guess, ref: np.ndarray, units: float = math.inf
    ) -> RawSolution:
        """Newton's method from ``g`` within ``units`` work units (charged to the budget)."""
        limit = units if math.isfinite(units) else None
        raw = newton.solve(self.data, g.X, reference=ref, max_units=limit)
        if self.budget is not None:
            self.budget.charge_solve(raw)
            if raw.status == "work limit":
                self.budget.stop(
                    f"deadline: a Newton solve stopped after {raw.iterations} steps "
                    f"({units:.0f} work units)"
                )
        return raw

    def failover(self, g: Guess, failed: RawSolution, ref: np.ndarray) -> RawSolution:
        """IPOPT from ``g`` after Newton's ``failed`` solve: it carries the time of both."""
        again = self.nlp_solve(self.solver("ipopt"), g, ref, failover=True)
        return dataclasses.replace(
            again,
            solve_time_s=again.solve_time_s + failed.solve_time_s,
            failover=f"newton: {failed.status}",
        )

    def newton_start(self, newton: CondensedNewton, g: Guess, ref: np.ndarray) -> RawSolution:
        """Without a budget: Newton's method from ``g``, settled (:meth:`settle`)."""
        return self.settle(g, self.newton_solve(newton, g, ref), ref)

    def settle(self, g: Guess, raw: RawSolution, ref: np.ndarray) -> RawSolution:
        """Without a budget, Newton's ``raw`` from ``g`` as the search keeps it: IPOPT
        when it did not converge; and when it converged holding a standstill the
        release test would let go (:data:`~pursuit_ocp.solvers.active_set.HELD`: a
        crawl held standing) IPOPT too, the better of the two kept, so that without a
        deadline the plan is as good as IPOPT's."""
        if raw.success and raw.status != HELD:
            return raw
        again = self.failover(g, raw, ref)
        if raw.success and not (again.success and again.cost < raw.cost):
            return raw
        return again


def _classified(
    batch: "_Batch", newton: CondensedNewton, guesses: Sequence[Guess], ref: np.ndarray
) -> list[RawSolution]:
    """Newton's method from every guess, then IPOPT for the failed starts whose guess's
    homotopy class (:func:`~pursuit_ocp.planning.homotopy.passing`) no converged start
    reached: a class already found needs no second optimum to be classified, and an
    IPOPT failover costs tens of Newton solves."""
    data = batch.data
    t = np.linspace(data.t0, data.t_final, batch.nodes + 1)

    def sides(X: np.ndarray) -> tuple[int, ...]:
        return tuple(int(s) for s in passing(t, X[0], X[1], data).sides)

    first = [(g, batch.newton_solve(newton, g, ref)) for g in guesses]
    found: set[tuple[int, ...]] | None = None  # classified only once a start failed
    raws = []
    for g, raw in first:
        if not raw.success and found is None:  # the classes Newton's method reached
            found = {sides(r.X) for _, r in first if r.success}
        if raw.success or sides(g.X) not in cast(set, found):
            raw = batch.settle(g, raw, ref)
        raws.append(raw)
    return raws


def _out_of_budget(budget: Budget | None, launched: int, planned: int) -> None:
    """Record that the budget stopped a batch of starts after ``launched`` of ``planned``."""
    assert budget is not None  # only a budget stops a batch
    budget.stop(
        f"deadline: {launched} of {planned} starts launched before the budget "
        f"({budget.describe()}) ran out"
    )
