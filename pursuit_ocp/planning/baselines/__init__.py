"""Benchmark planners of the paper's Sec. 5.3, pluggable into the same closed loop.

The shared interface is :data:`pursuit_ocp.controller.Planner`::

    planner(data: ProblemData, initial_guesses=None) -> PlanResult

:func:`~pursuit_ocp.controller.run_mission` calls it at every replan with the
problem of that replan: ``data.start`` (the robot's pose estimate),
``[data.t0, data.t_final = T_int]``, the *predicted* target and obstacle
trajectories (``data.target(t)``, ``data.obstacles[i](t)``), margins, weights
and ``v_max``. It must return a :class:`~pursuit_ocp.solution.PlanResult` whose
trajectory runs from ``(t0, start)`` to ``(T_int, data.target_end())`` with
``0 <= v < v_max`` and outside the predicted margins -- otherwise the loop
keeps the previous plan (a fallback). ``initial_guesses`` is a warm start
(:class:`~pursuit_ocp.initial.Guess` tuple) that a planner may ignore. The
same robot and PID then track the plan until the next replan.

Methods (names as used by ``pursuit-compare --methods``):

====================  ===================================================================
``log-barrier``       the proposed method, eq. (5) (``controller.default_planner``)
``apf``               :class:`ArtificialPotentialField` (Khatib)
``deviated-pursuit``  :class:`DeviatedPursuit` (LOS + constant deviation)
``rendezvous``        :class:`RendezvousGuidance` (ZEM / t_go, collision cones)
``icqo``              :class:`ICQOPlanner` (quadratic penalties, same OCP framework)
====================  ===================================================================
"""
from __future__ import annotations

from ...scenario.config import Scenario
from .icqo import ICQOPlanner, ICQOTranscription
from .laws import ArtificialPotentialField, DeviatedPursuit, RendezvousGuidance
from .reactive import (ReactivePlanner, Situation, collision_cones, heading_reversals,
                       nearest_admissible)

__all__ = ["METHODS", "make_planner", "ReactivePlanner", "Situation", "ArtificialPotentialField",
           "DeviatedPursuit", "RendezvousGuidance", "ICQOPlanner", "ICQOTranscription",
           "collision_cones", "nearest_admissible", "heading_reversals"]

#: Method names, in the order ``pursuit-compare`` runs and prints them.
METHODS = ("log-barrier", "apf", "deviated-pursuit", "rendezvous", "icqo")

_REACTIVE = {"apf": ArtificialPotentialField, "deviated-pursuit": DeviatedPursuit,
             "rendezvous": RendezvousGuidance}


def make_planner(method: str, scenario: Scenario, **params):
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
    ValueError
        For an unknown method or parameter.
    """
    if method == "log-barrier":
        if params:
            raise ValueError(f"log-barrier takes its settings from the scenario, got {params}")
        from ...mission.loop import default_planner

        return default_planner(scenario)
    if method == "icqo":
        params = {"nodes": scenario.solver.nodes,
                  "max_starts": min(8, scenario.solver.max_starts), **params}
        cls = ICQOPlanner
    elif method in _REACTIVE:
        cls = _REACTIVE[method]
    else:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    try:
        return cls(**params)
    except TypeError as exc:
        raise ValueError(f"{method}: {exc}") from None
