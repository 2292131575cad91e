"""Planning a scenario: the one dispatch between the direct and the indirect method.

:func:`plan` turns a :class:`~pursuit_ocp.scenario.config.Scenario` into its
:class:`~pursuit_ocp.model.problem.ProblemData`, plans it directly
(:func:`~pursuit_ocp.planning.multistart.plan_direct`) and, for
``solver.method: indirect``, seeds the PMP boundary value problem
(:func:`~pursuit_ocp.solvers.bvp.solve_indirect`) with that plan.
:func:`default_planner` is the same direct planner as a :data:`Planner`, the
callable the closed loop replans with.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

from ..errors import SolverError
from ..scenario import registry
from ..scenario.config import Scenario, SolverConfig
from ..model.problem import ProblemData, problem_from_scenario
from ..model.solution import PlanResult
from ..solvers.bvp import solve_indirect
from .budget import Budget, clock_of
from .initial import Guess
from .multistart import plan_direct

__all__ = ["plan", "solver_kwargs", "default_planner", "plan_budget", "Planner", "METHODS"]

#: ``planner(data, initial_guesses=None) -> PlanResult``; None guesses = multi-start. A
#: planner may also take ``budget`` (a :class:`~pursuit_ocp.planning.budget.Budget` or
#: None): the closed loop then passes each replan's deadline.
Planner = Callable[..., PlanResult]

#: ``solver.method``: direct NLP, indirect PMP BVP (seeded by a direct plan), or both
#: (the direct plan, certified by the indirect one).
METHODS = ("direct", "indirect", "both")
registry.register("solver.method", METHODS)


def solver_kwargs(cfg: SolverConfig) -> dict[str, Any]:
    """The keyword arguments of :func:`~pursuit_ocp.planning.multistart.plan_direct` that a
    ``SolverConfig`` sets."""
    return {
        "nodes": cfg.nodes,
        "max_starts": cfg.max_starts,
        "backend": cfg.backend,
        "safety_epsilon": cfg.safety_epsilon,
        "tolerance": cfg.tolerance,
        "hard_margins": cfg.margin_constraints == "hard",
    }


def plan_budget(scenario: Scenario, within: Optional[Budget] = None) -> Optional[Budget]:
    """The budget of one plan: ``solver.max_time`` on the scenario's clock
    (:func:`~pursuit_ocp.planning.budget.clock_of`), inside ``within`` if given; None when
    neither bounds it."""
    max_time = scenario.solver.max_time
    if within is not None:
        return within.capped(max_time)
    return None if max_time is None else Budget(max_time, clock_of(scenario))


def default_planner(scenario: Scenario, nodes: Optional[int] = None) -> Planner:
    """:func:`~pursuit_ocp.planning.multistart.plan_direct` with the scenario's solver settings
    (``nodes`` overrides ``solver.nodes``); each plan within ``solver.max_time`` and the
    ``budget`` it is given (:func:`plan_budget`)."""
    kwargs = solver_kwargs(scenario.solver)
    if nodes is not None:
        kwargs["nodes"] = int(nodes)

    def planner(
        data: ProblemData,
        initial_guesses: tuple[Guess, ...] | None = None,
        budget: Optional[Budget] = None,
    ) -> PlanResult:
        budget = plan_budget(scenario, budget)
        return plan_direct(data, initial_guesses=initial_guesses, budget=budget, **kwargs)

    return planner


def plan(scenario: Scenario, *, method: str | None = None, nodes: int | None = None) -> PlanResult:
    """Plan a scenario open loop (true target and obstacle laws).

    Parameters
    ----------
    scenario : Scenario
    method : {'direct', 'indirect'}, optional
        Default: the scenario's ``solver.method`` ('both' plans directly).
    nodes : int, optional
        Override of ``solver.nodes``.

    Returns
    -------
    PlanResult
        A :class:`~pursuit_ocp.solvers.base.DirectPlan`, or for the indirect method an
        :class:`~pursuit_ocp.solvers.bvp.IndirectPlan`.

    Raises
    ------
    SolverError
        For a ``method`` other than 'direct' or 'indirect'.
    """
    cfg = scenario.solver
    method = method or ("direct" if cfg.method == "both" else cfg.method)
    if method not in ("direct", "indirect"):
        raise SolverError(f"method must be 'direct' or 'indirect', got {method!r}")
    data = problem_from_scenario(scenario)
    kwargs = solver_kwargs(cfg)
    if nodes is not None:
        kwargs["nodes"] = nodes
    direct = plan_direct(data, budget=plan_budget(scenario), **kwargs)
    if method == "indirect":
        return solve_indirect(data, seed=direct)
    return direct
