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
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Callable

__all__ = ["Evaluations", "counted", "FGH_UNITS", "F_UNITS", "FACTOR_UNITS", "HELD_UNITS", "KINDS"]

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
    """

    fgh: int = 0
    f: int = 0
    factorizations: int = 0
    held: int = 0
    limit: float = float("inf")

    def reset(self, limit: float = float("inf")) -> None:
        """Zero the counts and set the ``limit`` (work units) of the next solve."""
        self.fgh = self.f = self.factorizations = self.held = 0
        self.limit = float(limit)

    def units(self) -> float:
        """The work units counted so far, at the prices of this module (linear in the
        counts: a replan's units are its solves' counts at the same prices)."""
        return (
            FGH_UNITS * self.fgh
            + F_UNITS * self.f
            + FACTOR_UNITS * self.factorizations
            + HELD_UNITS * self.held
        )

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
