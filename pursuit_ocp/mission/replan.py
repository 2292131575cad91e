"""One replan of the shrinking-horizon loop: the problem, the attempts, the acceptance check.

* :func:`replan_problem` -- pure: the :class:`~pursuit_ocp.model.problem.ProblemData`
  from the robot's position to the predicted target at T_int, with the silent
  problem repairs returned as log notes (defined in
  :mod:`~pursuit_ocp.mission.replan_setup`, re-exported here).
* :func:`check_plan` -- why a plan must not be adopted; :func:`warm_guess`,
  :func:`tracking_reference`, :func:`hold_plan` -- the warm start, the reference the
  tracker follows, the stand-in without a plan (defined in :mod:`~pursuit_ocp.mission.plans`,
  re-exported here).
* :class:`Replanner` -- the replan policy: warm start from the plan in force,
  then ``replan_max_starts`` homotopy guesses (the planner's full multi-start
  search for the first plan); no attempt when the predicted target end is out
  of reach; a rejected replan keeps the previous plan (``fallback``), and so
  does one over its deadline (``controller.replan_budget``, logged ``deadline``;
  :mod:`~pursuit_ocp.mission.deadline`); between plans of different homotopy classes
  it keeps the class in force unless the other is clearly cheaper
  (``controller.commitment``, :mod:`~pursuit_ocp.mission.commitment`). It keeps
  the plan in force and one ``replans`` entry per replan, each with the viewer's
  :data:`DETAIL_KEYS` (the plan in force, whether it was adopted, a rejected
  plan, the predictions on the plan's grid; :func:`replan_details`, defined in
  :mod:`~pursuit_ocp.mission.details`), filled in when the entries are read rather
  than inside the replan's time.

Units: s, m, m/s.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any, Optional

import numpy as np

from ..model.problem import ProblemData
from ..model.solution import PlanResult, Trajectory
from ..planning.initial import homotopy_guesses
from ..planning.budget import Budget, clock_of
from ..planning.plan import Planner
from ..scenario.config import Scenario
from .commitment import Commitment
from .deadline import Late, PlannerCall, mark_deadline, replan_budget
from .details import DETAIL_KEYS, replan_details
from .events import Note
from .intent import Prediction
from .plans import MARGIN_TOLERANCE, check_plan, hold_plan, tracking_reference, warm_guess
from .replan_setup import replan_problem

__all__ = [
    "Replanner",
    "replan_problem",
    "check_plan",
    "warm_guess",
    "tracking_reference",
    "hold_plan",
    "replan_details",
    "MARGIN_TOLERANCE",
    "DETAIL_KEYS",
]


def _interior(result: PlanResult) -> bool:
    """Whether ``result`` is a feasible unconverged plan (``DirectPlan.interior``)."""
    return bool(getattr(result, "interior", False))


def _feasible_at_deadline(
    result: Optional[PlanResult], data: ProblemData, why: Optional[str], notes: list
) -> Optional[str]:
    """Why a plan cut short by its budget must not be adopted (None if it may).

    A search the deadline stopped before any start converged may still return a Newton
    iterate strictly inside the problem's domain (``DirectPlan.interior``): it joins the
    pose to the predicted target end and keeps every predicted margin, only it is not yet
    optimal. It is adopted if it passes every other check of :func:`check_plan` (margins
    included, between nodes too); the plan in force, made for an older prediction, would
    not reach the new target end. A note ``unconverged`` says so."""
    if why is None or result is None or not _interior(result):
        return why
    again = check_plan(replace(result, success=True), data)
    if again is None:
        notes.append(
            Note(
                "unconverged",
                f"deadline: adopting the solver's feasible iterate ({result.status}, "
                f"J {result.cost:.4g}), not yet converged",
            )
        )
    return again


# -- the policy -------------------------------------------------------------------------
class Replanner:
    """The replan policy of one mission and the plan in force.

    Parameters
    ----------
    scenario : Scenario
    planner : Planner
        ``planner(data, initial_guesses=None) -> PlanResult`` (given ``budget=`` too
        when it takes one); an exception it raises counts as a rejected attempt.
    nodes : int
        N of every plan and warm start.
    max_speed : float
        The robot's saturation speed, m/s.
    link : bool
        The robot is flown over a link (UDP, ROS 2): ``budget_clock: auto`` is then the
        wall clock, else the work clock (:func:`~pursuit_ocp.planning.budget.clock_of`).

    Attributes
    ----------
    current : PlanResult or None
        The plan in force (the hold stand-in until a plan is adopted).
    reference : Trajectory or None
        What the tracker follows (:func:`tracking_reference` of ``current``).
    speed_cap : float
        The barrier of the plan in force, m/s (inf before the first replan).
    plans : list of PlanResult
        Every adopted plan, in order.
    first_success : PlanResult or None
        The first adopted plan that converged (an unconverged iterate adopted at a
        deadline is not one).
    replans : list of dict
        One entry per replan (see :class:`~pursuit_ocp.mission.loop.MissionResult`). The
        viewer's :data:`DETAIL_KEYS` are not part of the replan (nothing decides on them):
        they are computed when this is read, so they do not count in ``replan_time_s``.
    count : int
        How many replans were made (without filling in the details).
    last : dict or None
        The newest entry (the same, without filling in the details).
    """

    def __init__(
        self, scenario: Scenario, planner: Planner, nodes: int, max_speed: float, link: bool
    ):
        self.scenario, self.planner, self.nodes = scenario, planner, nodes
        self.clock = clock_of(scenario, link)
        self.call = PlannerCall(planner)
        self.max_speed = max_speed
        self.t_int = scenario.mission.t_int
        self.current: Optional[PlanResult] = None
        self.reference: Optional[Trajectory] = None
        self.speed_cap = math.inf
        self.plans: list[PlanResult] = []
        self.first_success: Optional[PlanResult] = None
        self._replans: list[dict[str, Any]] = []
        self._starved = 0  # replans in a row that missed their deadline and adopted nothing
        self._unadopted = 0  # replans in a row that adopted nothing (controller.speed_relief)
        self._details: list[tuple[dict, ProblemData, Trajectory, bool, Optional[Trajectory]]] = []
        self.commitment = Commitment(scenario.controller.commitment)

    @property
    def replans(self) -> list[dict[str, Any]]:
        """The ``replans`` entries, their details filled in (see the class)."""
        for entry, data, in_force, adopted, rejected in self._details:
            entry.update(replan_details(data, in_force, adopted, rejected))
        self._details.clear()
        return self._replans

    @property
    def count(self) -> int:
        """How many replans were made."""
        return len(self._replans)

    @property
    def last(self) -> Optional[dict[str, Any]]:
        """The newest ``replans`` entry (its details perhaps not filled in yet), or None."""
        return self._replans[-1] if self._replans else None

    def replan(
        self,
        t: float,
        start: np.ndarray,
        target: Prediction,
        obstacles: tuple,
        active: Optional[tuple[str, ...]] = None,
        spreads: Optional[tuple] = None,
        velocity: Optional[np.ndarray] = None,
        started: Optional[float] = None,
    ) -> list[Note]:
        """Replan at ``t`` s from ``start`` (m) against the predictions; adopt the plan or
        fall back, append the ``replans`` entry. Returns the log notes, in order.

        ``active`` names the obstacles the plan accounts for (``obstacles`` are theirs,
        in scenario order); None: all of them. ``spreads``: their position uncertainty
        (:class:`~pursuit_ocp.mission.uncertainty.Spread`, same order), if known.
        ``velocity`` (2,) m/s is the robot's velocity vector now (:func:`replan_problem`).
        ``started`` is ``time.perf_counter()`` when the replan began (before the
        prediction; default: now): the budget and ``replan_time_s`` count from it."""
        started = time.perf_counter() if started is None else started
        # The first plan's budget is the search's; later ones keep to the replan deadline,
        # its largest (replan_budget_max) while the robot still holds without a plan.
        first, held = self.count == 0, not self.plans
        budget = replan_budget(self.scenario, first, started, self.clock, self._starved, held)
        current = self.current.trajectory if self.current is not None else None
        scenario = (
            self.scenario
            if active is None
            else replace(
                self.scenario,
                obstacles=tuple(o for o in self.scenario.obstacles if o.name in active),
            )
        )
        data, notes = replan_problem(
            scenario,
            t,
            start,
            target,
            obstacles,
            max_speed=self.max_speed,
            current=current,
            spreads=spreads,
            velocity=velocity,
            unadopted=self._unadopted,
        )
        entry = self._entry(t, data)
        self.commitment.start(data)
        attempts = self._attempts(data)
        need = float(np.hypot(*(data.target_end() - data.start))) / (data.t_final - data.t0)
        if need >= data.v_max:  # no solve can succeed: do not spend the time
            attempts = []
            entry.update(
                status="unreachable",
                reason=f"the predicted target end needs {need:.3g} m/s > v_max",
            )
            notes.append(Note("skipped", f"replan skipped: {entry['reason']}"))
        adopted, rejected = self._solve(attempts, data, entry, notes, budget)
        starved = adopted is None and bool(entry["deadline"])
        self._starved = self._starved + 1 if starved else 0
        self._unadopted = self._unadopted + 1 if adopted is None else 0
        if adopted is not None:
            self._adopt(t, adopted, data, entry, notes)
        elif self.current is None:
            self.current, self.speed_cap = hold_plan(start, t, self.t_int), 0.0
            self.reference = self.current.trajectory
            notes.append(Note("fallback", "no plan could be produced: holding position"))
        else:
            notes.append(Note("fallback", "keeping the previous plan (fallback)"))
        assert self.current is not None and self.current.trajectory is not None  # set above
        entry.update(dict.fromkeys(DETAIL_KEYS))  # in their place; filled in when read
        self._details.append((entry, data, self.current.trajectory, adopted is not None, rejected))
        entry["budget_s"] = budget.seconds if budget is not None else None
        entry["work_units"] = float(budget.units) if budget is not None else None
        entry["work"] = dict(budget.counts) if budget is not None else None
        entry["replan_time_s"] = time.perf_counter() - started - entry["build_time_s"]
        self._replans.append(entry)
        if adopted is not None:  # after the clock: off, judging the class decides nothing
            notes.extend(self.commitment.adopted(adopted, data))
        return notes

    def _entry(self, t: float, data: ProblemData) -> dict:
        return {
            "t": float(t),
            "solve_time_s": 0.0,
            "replan_time_s": 0.0,
            "build_time_s": 0.0,
            "deadline": False,
            "status": "",
            "iterations": 0,
            "fallback": True,
            "horizon_s": float(self.t_int - t),
            "warm_start": False,
            "multistart": False,
            "cost": None,
            "v_max": float(data.v_max),
            "w_b": {n: float(w) for n, w in zip(data.names, data.w_b)},
            "margins": {n: float(d) for n, d in zip(data.names, data.margins)},
            "target_end": data.target_end().tolist(),
            "reason": "",
        }

    def _attempts(self, data: ProblemData) -> list:
        """``(kind, () -> initial guesses)``, built lazily; None guesses = multi-start."""
        nodes = self.nodes
        if self.current is not None and (self.current.success or _interior(self.current)):
            prev = self.current.trajectory
            assert prev is not None  # an adopted plan passed check_plan
            max_starts = self.scenario.controller.replan_max_starts
            return [
                ("warm", lambda: (warm_guess(prev, data, nodes),)),
                ("multistart", lambda: tuple(homotopy_guesses(data, nodes, max_starts=max_starts))),
            ]
        return [("multistart", lambda: None)]  # the planner's own (full) multi-start search

    def _solve(
        self, attempts, data: ProblemData, entry: dict, notes: list, budget: Optional[Budget]
    ):
        """The first attempt whose plan passes :func:`check_plan` (None if none does), and
        the last rejected plan's trajectory (None if no attempt produced one). With a
        ``budget``, no attempt starts once it is spent and a late plan is dropped. With
        ``controller.commitment`` the plan is the committed choice among the attempt's
        optima (:meth:`~pursuit_ocp.mission.commitment.Commitment.accept`)."""
        rejected = None
        for kind, guesses in attempts:
            if budget is not None and budget.expired():
                mark_deadline(budget, f"no time left for the {kind} attempt", entry, notes)
                break
            wall = time.perf_counter()
            try:
                result = self.call(data, guesses(), budget)
                why = check_plan(result, data)
            except Late as late:  # the wall clock ran out; the previous plan stays
                entry["solve_time_s"] += time.perf_counter() - wall
                entry.update(status="deadline", reason=f"{kind}: {late}")
                mark_deadline(budget, str(late), entry, notes)
                break
            except Exception as exc:  # a broken planner must not end the mission
                result, why = None, f"planner raised {type(exc).__name__}: {exc}"
            if result is not None:
                entry["build_time_s"] += float(result.stats.build_time_s)
            entry["solve_time_s"] += (
                result.stats.solve_time_s if result is not None else time.perf_counter() - wall
            )
            entry["iterations"] += int(result.stats.iterations) if result is not None else 0
            entry["status"] = result.status if result is not None else "exception"
            entry["warm_start" if kind == "warm" else "multistart"] = True
            cut = getattr(result, "deadline", "")
            if why is None and budget is not None and budget.expired() and not cut:
                why = "the plan came after the deadline"
                mark_deadline(budget, why, entry, notes)
            elif cut:
                why = _feasible_at_deadline(result, data, why, notes)
                mark_deadline(budget, cut, entry, notes, adopted=why is None)
            if why is None:
                assert result is not None  # it passed check_plan
                return self.commitment.accept(result, lambda p: check_plan(p, data) is None), None
            if result is not None and result.trajectory is not None:
                rejected = result.trajectory
            entry["reason"] = f"{kind}: {why}"
            notes.append(Note("rejected", f"replan ({kind}) rejected: {why}"))
            if cut:  # the budget stopped this attempt: none is left for another
                break
        return None, rejected

    def _adopt(
        self, t: float, adopted: PlanResult, data: ProblemData, entry: dict, notes: list
    ) -> None:
        entry.update(fallback=False, cost=float(adopted.cost), reason="")
        self.current, self.speed_cap = adopted, float(data.v_max)
        assert adopted.trajectory is not None  # it passed check_plan
        self.reference = tracking_reference(adopted.trajectory)
        self.plans.append(adopted)
        if self.first_success is None and adopted.success:  # not an unconverged iterate
            self.first_success = adopted
        notes.append(
            Note(
                "replan",
                f"replan adopted ({'warm' if not entry['multistart'] else 'multi-start'}"
                f", {entry['iterations']} it, {entry['solve_time_s'] * 1e3:.0f} ms, "
                f"J {adopted.cost:.4g}, horizon {self.t_int - t:.2f} s)",
            )
        )
