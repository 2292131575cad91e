"""What a Newton solve of the fast path evaluated, and its cost in work units.

A Newton step is not one fixed amount of work: a step that is taken at once costs one
evaluation of the cost with its derivatives (``newton_fgh``) and one banded Cholesky
factorisation, but a failing solve also evaluates the line search's trial points (the
cost alone, ``newton_f``), refactorises under a growing Levenberg shift, and with node
margin bounds active solves the range-space KKT system of
:class:`~pursuit_ocp.solvers.node_margins.NodeMargins` (a factorisation per penalty level
tried, numpy work). :class:`Evaluations` counts those, and :meth:`Evaluations.units`
prices them in the work units of :mod:`pursuit_ocp.planning.budget` (the unit: one
``newton_fgh`` evaluation at N = 50 on CasADi's virtual machine, with its factorisation),
so that a budget of work units is a budget of time whatever the solve does.

The prices were measured by ``benchmarks/budget_calibration.py`` (seconds per count, fitted
over the Newton solves of hard missions' replans) and are ratios to the ``newton_fgh``
evaluation: the load of the machine cancels in them.

An evaluation is priced by its size: the unit is ``newton_fgh`` of the closed loop's problem
(N = 50, two obstacles, the turn term: :data:`REFERENCE_FGH_INSTRUCTIONS`), and an evaluation
of another problem costs its own instruction count over that (:func:`prices`). On the virtual
machine an evaluation's time is proportional to its instructions (10.0 ns each on the 2-core
machine, within 8 % from N = 12 to 100, one to four obstacles, with and without the turn term;
the largest deviation at N = 12 without it), so a step on the 12-interval grid of the
multi-start search costs about a quarter of a unit, and a budget buys the coarse starts it
can afford, not four times fewer.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Callable

__all__ = [
    "Evaluations",
    "counted",
    "prices",
    "FGH_UNITS",
    "F_UNITS",
    "FACTOR_UNITS",
    "HELD_UNITS",
    "KINDS",
    "REFERENCE_FGH_INSTRUCTIONS",
    "REFERENCE_F_INSTRUCTIONS",
]

#: Work units of one evaluation of the cost, gradient and Hessian (the unit itself).
FGH_UNITS = 1.0
#: Work units of one evaluation of the cost alone (a line-search trial point).
F_UNITS = 0.25
#: Work units of one banded Cholesky factorisation (a step has at least one; more under a
#: Levenberg shift or with node bounds held).
FACTOR_UNITS = 0.03
#: Work units of one step with active node margin bounds (the range-space KKT system).
HELD_UNITS = 1.5
#: The counts of :class:`Evaluations`, in order.
KINDS = ("fgh", "f", "factorizations", "held")
#: CasADi instructions of the unit's ``newton_fgh`` and of its ``newton_f``: N = 50, two
#: obstacles, the turn term (what the closed loop evaluates; ``tests/test_replan_budget.py``
#: checks both against the built functions).
REFERENCE_FGH_INSTRUCTIONS = 31823
REFERENCE_F_INSTRUCTIONS = 5886


def prices(fgh_instructions: int, f_instructions: int) -> tuple[float, float]:
    """Work units of one ``newton_fgh`` and one ``newton_f`` evaluation of a problem whose
    functions have these instruction counts (``casadi.Function.n_instructions``):
    :data:`FGH_UNITS` and :data:`F_UNITS` scaled by the counts over the unit's."""
    return (
        FGH_UNITS * fgh_instructions / REFERENCE_FGH_INSTRUCTIONS,
        F_UNITS * f_instructions / REFERENCE_F_INSTRUCTIONS,
    )


@dataclass
class Evaluations:
    """Counts of one solve's work (reset by :meth:`reset`), and a limit on it.

    Attributes
    ----------
    fgh : int
        Evaluations of cost, gradient and Hessian.
    f : int
        Evaluations of the cost alone.
    factorizations : int
        Banded Cholesky factorisations (every attempt under a Levenberg shift or a
        penalty level counts).
    held : int
        Newton steps with active node margin bounds.
    limit : float
        Work units (:meth:`units`) after which the iteration stops (``inf``: none).
    fgh_price, f_price : float
        Work units of one ``fgh`` and one ``f`` evaluation (:func:`prices`; default: the
        unit's own, :data:`FGH_UNITS` and :data:`F_UNITS`).
    """

    fgh: int = 0
    f: int = 0
    factorizations: int = 0
    held: int = 0
    limit: float = float("inf")
    fgh_price: float = FGH_UNITS
    f_price: float = F_UNITS

    def reset(self, limit: float = float("inf")) -> None:
        """Zero the counts and set the ``limit`` (work units) of the next solve."""
        self.fgh = self.f = self.factorizations = self.held = 0
        self.limit = float(limit)

    def units(self) -> float:
        """The work units counted so far: the evaluations at their prices, factorisations
        and held steps at this module's (linear in the counts)."""
        return (
            self.fgh_price * self.fgh
            + self.f_price * self.f
            + FACTOR_UNITS * self.factorizations
            + HELD_UNITS * self.held
        )

    def priced(self) -> dict[str, float]:
        """``{'fgh_units', 'f_units'}``: the work units of the evaluations counted so far."""
        return {"fgh_units": self.fgh_price * self.fgh, "f_units": self.f_price * self.f}

    def exhausted(self) -> bool:
        """Whether the counted work has reached :attr:`limit`."""
        return self.units() >= self.limit

    def counts(self) -> dict[str, int]:
        """``{kind: count}`` for :data:`KINDS`."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name in KINDS}


def counted(evaluate: Callable[[], None], counts: Evaluations, kind: str) -> Callable[[], None]:
    """``evaluate`` counting its calls in ``counts.<kind>`` (a kind of :data:`KINDS`)."""

    def call() -> None:
        setattr(counts, kind, getattr(counts, kind) + 1)
        evaluate()

    return call
