"""The replan deadline (``controller.replan_budget``): each replan's budget and the planner
call that keeps to it.

* :func:`replan_budget` -- the :class:`~pursuit_ocp.planning.budget.Budget` of one
  replan, or None: the first plan of a mission (made at the start, before the robot
  moves) has ``controller.first_plan_budget`` (None: only ``solver.max_time``); every
  replan after it ``replan_budget``, grown after replans that adopted nothing, and
  ``replan_budget_max`` at once while no plan has been adopted yet.
* :class:`PlannerCall` -- calls the planner with the budget when it takes one; on the
  wall clock it also waits at most the budget (plus :data:`GRACE_S`) for the answer,
  so a planner that ignores the budget cannot hold up the loop: its late plan is
  dropped (:class:`Late`); while it still runs, a new replan first waits for it
  (within its own budget) before its solve starts.

On the ``work`` clock (simulation) nothing here reads a clock: the budget is spent in
work units, and the same mission spends it the same way on every run. Units: s.
"""

from __future__ import annotations

import inspect
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, Optional

from ..model.problem import ProblemData
from ..model.solution import PlanResult
from ..planning.budget import REPLAN_UNITS, Budget
from ..planning.plan import Planner
from ..scenario.config import Scenario
from .events import Note

__all__ = ["replan_budget", "PlannerCall", "Late", "GRACE_S", "mark_deadline"]

#: On the wall clock a replan waits at most its budget plus this for the planner, s.
GRACE_S = 0.002


class Late(Exception):
    """The planner did not answer within the wall-clock budget (or was still busy)."""


def replan_budget(
    scenario: Scenario,
    first: bool,
    started: float,
    clock: str,
    starved: int = 0,
    held: bool = False,
) -> Optional[Budget]:
    """The budget on ``clock`` (``work`` or ``wall``) of a replan that started at ``started``
    (``time.perf_counter()``, before the prediction): ``replan_budget``, or for the
    ``first`` plan (t = 0, the robot at rest) ``controller.first_plan_budget`` in work
    units whatever ``clock`` is (None: that one is null). On the work clock the replan's
    fixed cost (prediction, problem, checks) is charged.

    ``starved`` replans in a row before this one ran out of their deadline and adopted
    nothing: each doubles the budget, up to ``controller.replan_budget_max``. A robot that
    keeps flying a plan made seconds ago on old predictions is worse off than one whose
    replan takes a few budgets, once: the deadline gives way, boundedly. While no plan
    has been adopted (``held``: the robot holds, the safety layer its only guide) a
    replan after the first has ``replan_budget_max`` at once: the replan after t = 0 is
    bounded by it whatever happened."""
    ctl = scenario.controller
    seconds = ctl.first_plan_budget if first else ctl.replan_budget
    if seconds is None:
        return None
    if not first and ctl.replan_budget_max is not None and (starved > 0 or held):
        grown = ctl.replan_budget_max if held else seconds * 2.0**starved
        seconds = min(grown, ctl.replan_budget_max)
    # The first plan's budget is work, on every clock: the robot is at rest while it is
    # made, what bounds it is the search (not the machine), and so it is the same plan on
    # every machine and load.
    budget = Budget(seconds, "work" if first else clock, started=started)
    budget.charge(REPLAN_UNITS, replans=1)
    return budget


def mark_deadline(
    budget: Optional[Budget], why: str, entry: dict, notes: list, adopted: bool = False
) -> None:
    """Mark a ``replans`` entry as having run out of its budget (``deadline`` True) and
    append the ``deadline`` note: ``why``, and whether the best plan so far was
    ``adopted``. ``budget`` None: the plan's own ``solver.max_time`` ran out."""
    then = "the best plan so far is adopted" if adopted else "no plan from this replan"
    what = f"replan over its budget of {budget.describe()}" if budget else "plan over max_time"
    data: dict[str, Any] = {"adopted": adopted}
    if budget is not None:
        data.update(budget_s=budget.seconds, clock=budget.clock, work_units=budget.units)
    entry["deadline"] = True
    notes.append(Note("deadline", f"{what}: {why}; {then}", data))


class PlannerCall:
    """The planner, called under a replan's budget.

    Parameters
    ----------
    planner : Planner
        Given ``budget=`` only if its signature has that parameter. A call under a
        budget on the ``wall`` clock runs on one worker thread and is waited for at most
        the remaining budget plus :data:`GRACE_S`; on the ``work`` clock (and without a
        budget) it runs here.
    """

    def __init__(self, planner: Planner):
        self.planner = planner
        try:
            self.takes_budget = "budget" in inspect.signature(planner).parameters
        except (TypeError, ValueError):  # no signature to inspect (a builtin)
            self.takes_budget = False
        self._worker: Optional[ThreadPoolExecutor] = None
        self._running: Optional[Future] = None

    def __call__(self, data: ProblemData, guesses: Any, budget: Optional[Budget]) -> PlanResult:
        """``planner(data, initial_guesses=guesses[, budget=budget])``.

        Raises
        ------
        Late
            On the wall clock, when the answer did not come within the budget, or an
            earlier late call still runs.
        """
        kwargs: dict[str, Any] = {"initial_guesses": guesses}
        if self.takes_budget:
            kwargs["budget"] = budget
        if budget is None or budget.clock != "wall":
            return self.planner(data, **kwargs)
        if self._running is not None and not self._running.done():
            try:  # an earlier late call still runs: wait for it within this budget
                self._wait(self._running, budget)
            except Late:
                raise Late("the planner is still busy with an earlier late replan") from None
        if self._worker is None:
            self._worker = ThreadPoolExecutor(1, thread_name_prefix="pursuit-replan")
        self._running = self._worker.submit(self.planner, data, **kwargs)
        return self._wait(self._running, budget)

    @staticmethod
    def _wait(future: Future, budget: Budget) -> Any:
        """``future``'s result within what remains of ``budget`` (+ :data:`GRACE_S`)."""
        while True:  # the deadline moves when build time is credited back
            wait = budget.remaining_s() + GRACE_S
            if wait <= 0:
                raise Late(f"no answer within the budget (+ {GRACE_S * 1e3:g} ms)")
            try:
                return future.result(timeout=wait)
            except TimeoutError:
                continue

    def close(self) -> None:
        """Let the worker thread end (a late call still running finishes first)."""
        if self._worker is not None:
            self._worker.shutdown(wait=False)
            self._worker = None
