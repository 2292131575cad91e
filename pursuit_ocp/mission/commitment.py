"""Commitment to a homotopy class between replans (``controller.commitment``).

Two classes of plan (each obstacle passed on one side or the other,
:mod:`~pursuit_ocp.planning.homotopy`) can cost nearly the same. Then noise in the
predictions decides which one a replan finds cheapest, and successive replans
flip between them: the robot swerves one way, then the other, and loses the
time both swerves cost. With a commitment ``c`` the replan keeps the class of
the plan in force unless a plan of another class is clearly cheaper:

    J_other < J_same - c * max(|J_same|, 1)

where ``J_same`` is the cheapest acceptable plan of this replan's attempt (a warm
start's one plan, a multi-start search's distinct optima) in the class in
force (floored at 1 as :func:`~pursuit_ocp.planning.multistart.distinct_optima`
floors its cost tolerance: costs can be near 0 or negative). Without an
acceptable plan in that class the cheapest plan of another class is taken (a
forced switch). Obstacles the plan in force kept away from
(:data:`~pursuit_ocp.planning.homotopy.NEAR_CLEARANCE`) do not define the class.

* :func:`alternatives` -- the other distinct optima of a multi-start result;
* :func:`choose` -- the committed choice among acceptable plans;
* :func:`switch_note` -- the ``class-switch`` log note of an adopted plan;
* :class:`Commitment` -- the replanner's part: the class in force, each replan's choice.

A switch is logged (``class-switch``) whether or not the commitment is on, so the
flip-flops of either setting can be counted; off, nothing else differs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from ..model.problem import ProblemData
from ..model.solution import PlanResult
from ..planning.homotopy import Passing, class_changes, passing
from ..planning.multistart import distinct_optima, trajectory_from_raw
from ..solvers.base import DirectPlan
from .events import Note

__all__ = ["Choice", "Commitment", "alternatives", "classify", "choose", "switch_note"]


@dataclass(frozen=True)
class Choice:
    """The plan a replan adopts and how it relates to the class in force.

    Attributes
    ----------
    plan : PlanResult
    passing : Passing
        Its class, judged against the replan's problem.
    changed : tuple of str
        The obstacles it passes on the other side from the plan in force (empty:
        the class is kept).
    declined : float or None
        The cost of the cheapest plan of another class that the commitment turned
        down (None: none was).
    forced : bool
        A switch because no acceptable plan of the class in force was found.
    """

    plan: PlanResult
    passing: Passing
    changed: tuple[str, ...] = ()
    declined: Optional[float] = None
    forced: bool = False


def classify(plan: PlanResult, data: ProblemData) -> Passing:
    """The class of an acceptable plan (it has a trajectory) against ``data``."""
    traj = plan.trajectory
    assert traj is not None  # only plans that passed check_plan are classified
    return passing(traj.t, traj.x, traj.y, data)


def alternatives(result: PlanResult, data: ProblemData) -> list[PlanResult]:
    """The other distinct local optima of a multi-start ``result``, as plans.

    A :class:`~pursuit_ocp.solvers.base.DirectPlan` keeps every solve of its
    search (``starts``); the converged ones on the plan's grid other than the
    chosen one are returned, cheapest first, each as a copy of ``result`` with its
    trajectory, cost and solve. Other results have none ([]).
    """
    if not isinstance(result, DirectPlan) or result.raw is None:
        return []
    raw, starts = result.raw, result.starts
    fine = [r for r in starts if r.X.shape == raw.X.shape and r is not raw]
    out: list[PlanResult] = []
    for r in distinct_optima([raw] + fine):
        same = abs(r.cost - raw.cost) <= 1e-4 * max(1.0, abs(raw.cost)) and bool(
            np.max(np.abs(r.X - raw.X)) <= 5e-2
        )
        if not same:
            out.append(
                dataclasses.replace(
                    result,
                    trajectory=trajectory_from_raw(r, data),
                    cost=float(r.cost),
                    raw=r,
                    status=r.status,
                    message=f"{result.message}; another local optimum (commitment)",
                )
            )
    return out


def choose(
    plans: Sequence[PlanResult],
    data: ProblemData,
    previous: Optional[Passing],
    commitment: float,
) -> Choice:
    """The committed choice among acceptable ``plans`` (see the module docstring).

    Parameters
    ----------
    plans : sequence of PlanResult
        Candidates of one replan, each acceptable for ``data`` (non-empty).
    data : ProblemData
        The replan's problem (the predictions the candidates are judged against).
    previous : Passing or None
        The class of the plan in force (None: no plan yet -- the cheapest wins).
    commitment : float
        The relative hysteresis ``c`` >= 0.
    """
    ranked = sorted(((p.cost, i, p) for i, p in enumerate(plans)), key=lambda r: r[:2])
    classes = [(p, classify(p, data)) for _, _, p in ranked]
    if previous is None:
        return Choice(*classes[0])
    changes = [class_changes(previous, c) for _, c in classes]
    same = [k for k, ch in enumerate(changes) if not ch]
    other = [k for k, ch in enumerate(changes) if ch]
    if not same:  # nothing acceptable in the class in force: a forced switch
        return Choice(*classes[0], changed=changes[0], forced=True)
    s = same[0]
    j_same = float(classes[s][0].cost)
    if not other:
        return Choice(*classes[s])
    o = other[0]
    j_other = float(classes[o][0].cost)
    if j_other < j_same - commitment * max(abs(j_same), 1.0):
        return Choice(*classes[o], changed=changes[o])
    return Choice(*classes[s], declined=j_other if j_other < j_same else None)


def switch_note(previous: Passing, choice: Choice, commitment: Optional[float]) -> Note:
    """The ``class-switch`` note of an adopted plan that changed class."""
    return Note(
        "class-switch",
        f"homotopy class switch: {', '.join(choice.changed)} passed on the other side "
        f"({previous.label() or '-'} -> {choice.passing.label() or '-'}, "
        f"J {choice.plan.cost:.4g}, commitment {commitment or 0:g}"
        f"{'; no plan of the class in force' if choice.forced else ''})",
        {
            "obstacles": list(choice.changed),
            "before": previous.label(),
            "after": choice.passing.label(),
            "cost": float(choice.plan.cost),
            "commitment": float(commitment or 0.0),
            "forced": choice.forced,
        },
    )


class Commitment:
    """The replanner's commitment: the class of the plan in force and each replan's choice.

    Parameters
    ----------
    fraction : float or None
        ``controller.commitment`` (None or 0: off -- an attempt's plan is adopted as it
        is, as without this class; switches are still logged).

    Attributes
    ----------
    passing : Passing or None
        The class of the plan in force, judged against the problem it was made for
        (None before the first plan).

    Notes
    -----
    The choice is among the optima one attempt found: a warm start gives one plan
    (adopted whatever its class), a multi-start search all its distinct optima. An
    earlier version also ran the multi-start search when a warm start had slid into
    another class; on the hard missions it never found a plan of the class in force
    (26 switches, all forced) and only spent the budget, so it was dropped.
    """

    def __init__(self, fraction: Optional[float]):
        self.fraction = float(fraction or 0.0)
        self.passing: Optional[Passing] = None
        self._choice: Optional[Choice] = None
        self._data: Optional[ProblemData] = None

    def start(self, data: ProblemData) -> None:
        """A new replan, for ``data``."""
        self._choice, self._data = None, data

    def accept(self, result: PlanResult, acceptable: Callable[[PlanResult], bool]) -> PlanResult:
        """The plan to adopt now that an attempt produced the acceptable ``result``: the
        committed choice among it and its acceptable :func:`alternatives`
        (``acceptable(plan)`` says whether one may be adopted). Off, or before the first
        plan, ``result`` itself."""
        if not self.fraction or self.passing is None:
            return result
        assert self._data is not None  # start() opened this replan
        pool = [result] + [a for a in alternatives(result, self._data) if acceptable(a)]
        self._choice = choose(pool, self._data, self.passing, self.fraction)
        return self._choice.plan

    def adopted(self, plan: PlanResult, data: ProblemData) -> list[Note]:
        """Record ``plan`` (made for ``data``) as the plan in force; its ``class-switch``
        note if it changed class."""
        choice = self._choice
        if choice is None or choice.plan is not plan:
            now = classify(plan, data)
            changed = class_changes(self.passing, now) if self.passing is not None else ()
            choice = Choice(plan, now, changed)
        previous, self.passing = self.passing, choice.passing
        if previous is None or not choice.changed:
            return []
        return [switch_note(previous, choice, self.fraction)]
