"""The catalogue of planners ``pursuit-compare`` runs: :data:`METHODS` and :func:`make_planner`.

Every method is a :data:`~pursuit_ocp.planning.plan.Planner`; see
:mod:`pursuit_ocp.planning.baselines` for the interface and the methods.
"""

from __future__ import annotations

from typing import Callable

from ...errors import SolverError
from ...scenario.config import Scenario
from ..plan import Planner, default_planner
from .icqo import ICQOPlanner
from .laws import ArtificialPotentialField, DeviatedPursuit, RendezvousGuidance

__all__ = ["METHODS", "make_planner"]

#: Method names, in the order ``pursuit-compare`` runs and prints them.
METHODS = ("log-barrier", "apf", "deviated-pursuit", "rendezvous", "icqo")

_REACTIVE = {
    "apf": ArtificialPotentialField,
    "deviated-pursuit": DeviatedPursuit,
    "rendezvous": RendezvousGuidance,
}


def make_planner(method: str, scenario: Scenario, **params) -> Planner:
    """The planner of one method, configured for a scenario.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    scenario : Scenario
        Supplies ``solver.nodes`` / ``solver.max_starts`` for the optimal-control
        methods (``log-barrier``, ``icqo``).
    **params
        Keyword arguments of the method's class (e.g. ``delta=0.5`` for
        ``deviated-pursuit``, ``w_u=0.3`` for ``icqo``); not accepted for ``log-barrier``.

    Returns
    -------
    callable
        ``planner(data, initial_guesses=None) -> PlanResult``.

    Raises
    ------
    SolverError
        For an unknown method or parameter (a ``ValueError``).
    """
    if method == "log-barrier":
        if params:
            raise SolverError(f"log-barrier takes its settings from the scenario, got {params}")
        return default_planner(scenario)
    if method == "icqo":
        params = {
            "nodes": scenario.solver.nodes,
            "max_starts": min(8, scenario.solver.max_starts),
            **params,
        }
        cls: Callable[..., Planner] = ICQOPlanner
    elif method in _REACTIVE:
        cls = _REACTIVE[method]
    else:
        raise SolverError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    try:
        return cls(**params)
    except TypeError as exc:
        raise SolverError(f"{method}: {exc}") from None
