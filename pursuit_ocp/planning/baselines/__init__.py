"""Benchmark planners of the paper's Sec. 5.3, pluggable into the same closed loop.

The shared interface is :data:`pursuit_ocp.planning.plan.Planner`::

    planner(data: ProblemData, initial_guesses=None) -> PlanResult

:func:`~pursuit_ocp.mission.loop.run_mission` calls it at every replan with the
problem of that replan: ``data.start`` (the robot's pose estimate),
``[data.t0, data.t_final = T_int]``, the *predicted* target and obstacle
trajectories (``data.target(t)``, ``data.obstacles[i](t)``), margins, weights
and ``v_max``. It must return a :class:`~pursuit_ocp.model.solution.PlanResult` whose
trajectory runs from ``(t0, start)`` to ``(T_int, data.target_end())`` with
``0 <= v < v_max`` and outside the predicted margins -- otherwise the loop
keeps the previous plan (a fallback). ``initial_guesses`` is a warm start
(:class:`~pursuit_ocp.planning.initial.Guess` tuple) that a planner may ignore. The
same robot and PID then track the plan until the next replan.

Methods (names as used by ``pursuit-compare --methods``):

====================  ===================================================================
``log-barrier``       the proposed method, eq. (5) (``planning.default_planner``)
``apf``               :class:`ArtificialPotentialField` (Khatib)
``deviated-pursuit``  :class:`DeviatedPursuit` (LOS + constant deviation)
``rendezvous``        :class:`RendezvousGuidance` (ZEM / t_go, collision cones)
``icqo``              :class:`ICQOPlanner` (quadratic penalties, same OCP framework)
====================  ===================================================================
"""

from .catalog import METHODS, make_planner
from .icqo import ICQOPlan, ICQOPlanner, ICQOTranscription
from .laws import ArtificialPotentialField, DeviatedPursuit, RendezvousGuidance
from .reactive import (
    ReactiveDiagnostics,
    ReactivePlan,
    ReactivePlanner,
    Situation,
    collision_cones,
    heading_reversals,
    nearest_admissible,
)

__all__ = [
    "METHODS",
    "make_planner",
    "ReactivePlanner",
    "ReactivePlan",
    "ReactiveDiagnostics",
    "Situation",
    "ArtificialPotentialField",
    "DeviatedPursuit",
    "RendezvousGuidance",
    "ICQOPlanner",
    "ICQOPlan",
    "ICQOTranscription",
    "collision_cones",
    "nearest_admissible",
    "heading_reversals",
]
