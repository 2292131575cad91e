"""The time budget of a plan or a replan: a deadline on the wall clock or in work units.

A :class:`Budget` of ``seconds`` is spent either on the wall clock (``wall``:
``time.perf_counter`` since it started, build time credited back) or in
deterministic **work units** (``work``): every solve charges what it did, so the
same mission spends the same budget on every run and the simulated missions stay
reproducible. The currency is one evaluation of the fast path's cost with its
derivatives and its step (N = 50, two obstacles and the turn term, as the closed loop
solves; CasADi's virtual machine, ``PURSUIT_OCP_JIT=0``); an evaluation of a smaller
or larger problem is priced by its size, and what else a Newton solve evaluates
(line-search trial points, extra factorisations, steps with node margin bounds held) is
priced in it by
:mod:`pursuit_ocp.solvers.work`, and each solve reports it, so a failing solve is
charged what it cost, not its steps. An IPOPT iteration, the fixed cost of a solve and
of a replan (prediction, problem, acceptance check) are charged as their measured
multiples of the unit, and ``seconds`` maps to ``seconds / UNIT_TIME_S`` units.
The constants were measured on the 2-core machine by ``benchmarks/budget_calibration.py``
(a least-squares fit of measured replan times to the counted work; re-run it to
re-measure). With compiled functions (``PURSUIT_OCP_JIT=1``) an evaluation is about
10x faster, so a work budget then takes less wall time than its ``seconds``.

The multi-start search (:func:`~pursuit_ocp.planning.multistart.plan_direct`) asks
the budget before every start and caps each solve by what remains: Newton's
method by its work units (:meth:`Budget.newton_units`, the solve's ``max_units``),
IPOPT by an iteration callback (:meth:`Budget.ipopt_stop`, on the wall clock its
``max_wall_time``). A Newton start
that fails is handed to IPOPT only when what remains pays for a typical failover
(:meth:`Budget.affords_failover`, :data:`FAILOVER_ITERATIONS`): one stopped sooner
almost never converges, so the rest goes to the next start instead.

``controller.budget_clock`` (:data:`CLOCK_CHOICES`) picks the clock:
:func:`clock_of`. Units: s.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Optional

from ..scenario import registry
from ..scenario.config import Scenario
from ..solvers.base import RawSolution
from ..solvers.work import KINDS

__all__ = [
    "Budget",
    "CLOCKS",
    "CLOCK_CHOICES",
    "COUNTS",
    "clock_of",
    "UNIT_TIME_S",
    "IPOPT_ITERATION_UNITS",
    "NEWTON_SOLVE_UNITS",
    "IPOPT_SOLVE_UNITS",
    "REPLAN_UNITS",
    "BATCH_UNITS",
    "GUESS_UNITS",
    "FAILOVER_ITERATIONS",
    "FAILOVER_CAP_ITERATIONS",
]

#: What a budget counts (:attr:`Budget.counts`): what was charged, and the IPOPT
#: failovers it could not afford (``failovers_skipped``, charged nothing). The Newton
#: evaluations are counted and priced (``newton_fgh_units``, ``newton_f_units``: their
#: work units, :func:`~pursuit_ocp.solvers.work.prices`; a coarse grid's are cheaper).
COUNTS = (
    "replans",
    "newton_solves",
    "newton_steps",
    "newton_fgh",
    "newton_f",
    "newton_fgh_units",
    "newton_f_units",
    "newton_factorizations",
    "newton_held",
    "ipopt_solves",
    "ipopt_iterations",
    "failovers_skipped",
    "batches",
    "guesses",
)
#: The clocks a budget is measured on.
CLOCKS = ("work", "wall")
#: ``controller.budget_clock``: a clock, or ``auto`` (:func:`clock_of`).
CLOCK_CHOICES = ("auto", *CLOCKS)
registry.register("controller.budget_clock", CLOCK_CHOICES)

#: Seconds per work unit: one evaluation of the N = 50 turn-term derivatives (virtual
#: machine) with its share of the step (factorisation, line search, Python), on the idle
#: 2-core machine: the median over the replans with a single Newton solve of hard
#: missions 0-23, 415 us (``budget_calibration.py --n 24 --workers 1``, 2026-12-24; the
#: evaluation alone is 318 us, 10 ns per CasADi instruction). Until 2026-12-24 it was
#: 100 us, the price of the unit before units were sized (a plain N = 50 evaluation,
#: 2.7x cheaper): every work budget then took 4-5x the wall time it said (measured
#: 437 us a unit over 2663 replans of hard missions 0-199). Under load a unit takes
#: longer: the work clock does not follow the machine's load, the wall clock does.
UNIT_TIME_S = 4.2e-4
#: Work units of one IPOPT iteration (N = 50): fitted 5.46 (2026-12-18), 5.2-6.0 (2179-2482 us
#: an iteration, 2026-12-24).
IPOPT_ITERATION_UNITS = 5.5
#: Work units of a Newton solve's fixed cost (parameters, read-out); fitted 0.
NEWTON_SOLVE_UNITS = 1.0
#: Work units of an IPOPT solve's fixed cost; fitted 2.32.
IPOPT_SOLVE_UNITS = 2.3
#: Work units of a batch of starts' set-up (the reference samples of the predictions on
#: the half-grid): about 0.5 ms with four obstacles.
BATCH_UNITS = 1.2
#: Work units of building one start's guess (homotopy detours, a warm shift and its
#: controls): 3.5-4.5 ms for the 24 guesses of four obstacles, 0.34 ms a warm guess.
#: Uncharged, a multi-start replan took 1.3-1.65x the wall time its units said.
GUESS_UNITS = 0.4
#: Work units of a replan's fixed cost (prediction, problem, acceptance check, the
#: search's own bookkeeping): the median time outside the solver calls over the median
#: time of a unit in the solve (``budget_calibration.py --n 24 --workers 1``, its
#: single-solve line): 10.7 on 2026-12-24 once the predictions were cheaper to evaluate
#: (4.44 ms against 417 us; 9.8 on a slower run, against 11.1 before that change on the
#: same run's machine); 11.7 before it (4.8 ms against 406-415 us). The fixed cost is
#: about half of a 10 ms replan budget.
REPLAN_UNITS = 10.7 - BATCH_UNITS - GUESS_UNITS  # less those replans' batch and warm guess
#: IPOPT iterations a failover of a failed Newton start is given room for: the median of
#: the failovers that converged in the replans after t = 0 of hard missions 0-99 without a
#: budget (179 of 244; p90 60). Of 122 failovers that a 10 ms budget stopped sooner
#: (after 1-16 iterations), 2 converged.
FAILOVER_ITERATIONS = 18
#: IPOPT iterations a failover is stopped at under a budget: the p90 of those converging
#: failovers. A failover still running past it seldom converges (on the hard missions
#: that failed, 65-140 iterations without converging where other starts converged in
#: 38-50), so what remains of the budget goes to the next start.
FAILOVER_CAP_ITERATIONS = 60


def clock_of(scenario: Scenario, link: Optional[bool] = None) -> str:
    """The clock of a scenario's budgets: ``controller.budget_clock``, with ``auto`` as
    ``work`` for a robot simulated in-process and ``wall`` for one flown over a link.

    Parameters
    ----------
    scenario : Scenario
    link : bool, optional
        Whether the robot flown is across a link (UDP, ROS 2). None: judged from
        ``robot.kind`` (``unicycle`` is simulated). A mission simulated in-process
        keeps the work clock whatever ``robot.kind`` names, so its JSON is
        deterministic and it does not depend on the machine's load.
    """
    clock = scenario.controller.budget_clock
    if clock != "auto":
        return clock
    if link is None:
        link = scenario.robot.kind != "unicycle"
    return "wall" if link else "work"


class Budget:
    """A deadline of ``seconds`` on ``clock``; optionally inside a ``parent`` budget.

    Parameters
    ----------
    seconds : float
        The budget, s (``math.inf``: only the parent's limit).
    clock : {'work', 'wall'}
    parent : Budget, optional
        A budget this one is part of: its charges and credits are also the parent's,
        and what remains is the lesser of the two.
    started : float, optional
        ``time.perf_counter()`` at which the wall clock started (default: now).
    failover_cap : int, optional
        IPOPT iterations at which a failover of a failed Newton start is stopped
        (:data:`FAILOVER_CAP_ITERATIONS`; a budget inside a ``parent`` takes the parent's).

    Attributes
    ----------
    units : float
        Work units charged so far (counted on both clocks).
    counts : dict
        What was charged, by :data:`COUNTS` (what ``benchmarks/budget_calibration.py``
        fits times to).
    stopped : str
        Why the budget stopped work ('' while it has not).
    """

    def __init__(
        self,
        seconds: float,
        clock: str = "work",
        *,
        parent: Optional["Budget"] = None,
        started: Optional[float] = None,
        failover_cap: Optional[int] = None,
    ):
        if clock not in CLOCKS:
            raise ValueError(f"clock must be one of {CLOCKS}, got {clock!r}")
        if not seconds > 0:
            raise ValueError(f"seconds must be > 0, got {seconds!r}")
        self.seconds, self.clock, self.parent = float(seconds), clock, parent
        self.units = 0.0
        self.counts: dict[str, float] = dict.fromkeys(COUNTS, 0)
        self.stopped = ""
        self._t0 = time.perf_counter() if started is None else float(started)
        inherited = parent.failover_cap if parent is not None else FAILOVER_CAP_ITERATIONS
        self.failover_cap: int = int(inherited if failover_cap is None else failover_cap)
        if self.failover_cap < 1:
            raise ValueError(f"failover_cap must be >= 1, got {failover_cap!r}")
        self._credit = 0.0

    def capped(self, seconds: Optional[float]) -> "Budget":
        """A budget of at most ``seconds`` inside this one (this one when None)."""
        return self if seconds is None else Budget(seconds, self.clock, parent=self)

    def spent_s(self) -> float:
        """What this budget has spent, s (work units times :data:`UNIT_TIME_S` on ``work``)."""
        if self.clock == "work":
            return self.units * UNIT_TIME_S
        return time.perf_counter() - self._t0 - self._credit

    def remaining_s(self) -> float:
        """What remains, s (negative when overspent)."""
        left = self.seconds - self.spent_s()
        return left if self.parent is None else min(left, self.parent.remaining_s())

    def expired(self) -> bool:
        """Whether nothing remains."""
        return self.remaining_s() <= 0.0

    def charge(self, units: float, **counts: float) -> None:
        """Charge ``units`` of work (here and to the parent); ``counts`` add to
        :attr:`counts` (keys of :data:`COUNTS`)."""
        self.units += float(units)
        for key, n in counts.items():
            self.counts[key] += n
        if self.parent is not None:
            self.parent.charge(units, **counts)

    def credit(self, seconds: float) -> None:
        """Give back ``seconds`` of wall time that do not count (building a solver)."""
        self._credit += float(seconds)
        if self.parent is not None:
            self.parent.credit(seconds)

    def stop(self, why: str) -> None:
        """Record that the budget stopped work, and why (here and in the parent)."""
        self.stopped = self.stopped or why
        if self.parent is not None:
            self.parent.stop(why)

    def charge_solve(self, raw: RawSolution) -> None:
        """Charge one solve's work: its fixed cost plus, for Newton's method, what it
        evaluated (:class:`~pursuit_ocp.solvers.work.Evaluations`: line-search trial points
        and extra factorisations included; its steps if it did not say), or its IPOPT
        iterations times :data:`IPOPT_ITERATION_UNITS`."""
        steps = max(int(raw.iterations), 0)
        if raw.solver == "newton":
            ev = raw.evaluations or {}
            self.charge(
                NEWTON_SOLVE_UNITS + float(ev.get("units", steps)),
                newton_solves=1,
                newton_steps=steps,
                **{f"newton_{k}": int(ev.get(k, 0)) for k in KINDS},
                newton_fgh_units=float(ev.get("fgh_units", 0.0)),
                newton_f_units=float(ev.get("f_units", 0.0)),
            )
        else:
            units = IPOPT_SOLVE_UNITS + IPOPT_ITERATION_UNITS * steps
            self.charge(units, ipopt_solves=1, ipopt_iterations=steps)

    def _units_left(self) -> float:
        return self.remaining_s() / UNIT_TIME_S

    def newton_units(self) -> float:
        """The work units the next Newton solve may spend (its ``max_units``): what
        remains after the solve's fixed cost (``inf`` without a limit; below 1 not even
        one step fits)."""
        return self._units_left() - NEWTON_SOLVE_UNITS

    def affords_failover(self) -> bool:
        """Whether what remains pays for an IPOPT failover of :data:`FAILOVER_ITERATIONS`
        iterations and its fixed cost (always, without a limit)."""
        need = IPOPT_SOLVE_UNITS + IPOPT_ITERATION_UNITS * FAILOVER_ITERATIONS
        left = self._units_left()
        return not math.isfinite(left) or left >= need

    def ipopt_stop(self, max_iterations: Optional[int] = None) -> Callable[[int], bool]:
        """``stop(k) -> bool`` for IPOPT's iteration callback (``k`` the iteration): True
        once iteration ``k`` would exceed what remains (``work``), or the deadline has
        passed (``wall``: IPOPT's ``max_wall_time`` from what remains), or ``max_iterations``
        iterations are done (a cap of the solve's own, not the deadline's: not recorded
        in :attr:`stopped`)."""
        left = self._units_left() - IPOPT_SOLVE_UNITS

        def stop(k: int) -> bool:
            if max_iterations is not None and k > max_iterations:
                return True
            late = self.expired() if self.clock == "wall" else k * IPOPT_ITERATION_UNITS > left
            if late:
                self.stop(f"deadline: an IPOPT solve stopped at iteration {k} by the budget")
            return late

        return stop

    def describe(self) -> str:
        """``'10 ms (work clock)'``."""
        return f"{self.seconds * 1e3:.3g} ms ({self.clock} clock)"
