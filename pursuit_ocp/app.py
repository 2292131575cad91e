"""Run a scenario: the one dispatch between the open loop and the closed loop.

:func:`run_scenario` is what ``pursuit-solve`` and the sweep points
(:func:`~pursuit_ocp.sweeps.worker.run_point`) do with a scenario:

* open loop (``controller.mode: open-loop``): plan it with the true laws
  (:func:`~pursuit_ocp.planning.plan.plan`; ``solver.method: both`` plans
  directly and, with ``certify``, cross-checks that plan with the indirect
  method), then the metrics of the plan and its outcome;
* closed loop (``controller.mode: shrinking``): fly it with
  :func:`~pursuit_ocp.mission.loop.run_mission` on the scenario's simulated
  robot (or the ``robot`` given); metrics of what was executed.

Either way the answer is one :class:`ScenarioRun`, whose :meth:`ScenarioRun.to_dict`
is the result JSON object. Flights over the UDP bridge need an address and a
key: :func:`~pursuit_ocp.bridge.client.fly_mission` makes the mission, and
:meth:`ScenarioRun.from_mission` wraps it the same way.

Example::

    run = run_scenario(load_scenario("scenarios/ex1.yaml"))
    run.outcome, run.metrics.rmste, run.solve_time_s
    write_result_json(run.to_dict(), "ex1.json")
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .evaluation.metrics import Metrics, compute_metrics
from .evaluation.results import outcome_of, result_to_dict
from .mission.loop import MissionResult, run_mission
from .mission.robot import Robot
from .mission.sources import MeasurementSource, RecordingSource
from .model.problem import problem_from_scenario
from .model.solution import PlanResult
from .planning.certify import certify as certify_plan
from .planning.plan import plan
from .scenario.config import Scenario

__all__ = ["ScenarioRun", "run_scenario"]


@dataclass(frozen=True)
class ScenarioRun:
    """What running one scenario produced.

    Attributes
    ----------
    scenario : Scenario
    plan : PlanResult or None
        Open loop: the plan. Closed loop: the first plan adopted (None if none was).
    metrics : Metrics or None
        Of the plan (open loop; None without a trajectory) or of the executed
        trajectory against the ground truth (closed loop).
    outcome : str
        ``ok``, ``margin_violated``, ``missed`` or ``solver_failed``.
    cross_check : dict or None
        Open loop with ``solver.method: both`` (and ``certify``): the indirect
        method's check of the plan (:func:`~pursuit_ocp.planning.certify.certify`).
    mission : MissionResult or None
        Closed loop: the whole mission.
    source : MeasurementSource or None
        Closed loop from a camera source (:mod:`pursuit_ocp.camera`): its
        ``records`` become the JSON's ``measurements`` and its ``summary()`` the
        JSON's ``camera`` object.
    """

    scenario: Scenario
    plan: Optional[PlanResult]
    metrics: Optional[Metrics]
    outcome: str
    cross_check: Optional[dict] = None
    mission: Optional[MissionResult] = None
    source: Optional[MeasurementSource] = None

    @classmethod
    def from_mission(
        cls, scenario: Scenario, mission: MissionResult, source: Optional[MeasurementSource] = None
    ) -> "ScenarioRun":
        """The run of a closed-loop mission flown elsewhere (e.g. over the UDP bridge)."""
        return cls(scenario, mission.plan, mission.metrics, mission.outcome, None, mission, source)

    @property
    def solve_time_s(self) -> float:
        """Solver time, s: of the plan (open loop), of every replan summed (closed loop)."""
        if self.mission is not None:
            return sum(r["solve_time_s"] for r in self.mission.replans)
        assert self.plan is not None  # an open-loop run always has its plan
        return self.plan.stats.solve_time_s

    @property
    def build_time_s(self) -> float:
        """Solver construction time, s: of the plan, or of every adopted plan summed."""
        if self.mission is not None:
            return sum(p.stats.build_time_s for p in self.mission.plans)
        assert self.plan is not None  # an open-loop run always has its plan
        return self.plan.stats.build_time_s

    def to_dict(self, compact: bool = False) -> dict:
        """The result JSON object (:func:`~pursuit_ocp.evaluation.results.result_to_dict`);
        closed loop with the ``executed`` trajectory, the ``replans`` (with each replan's
        plan and predictions unless ``compact``) and the mission ``log``."""
        if self.mission is None:
            return result_to_dict(
                self.scenario, self.plan, self.metrics, cross_check=self.cross_check
            )
        m = self.mission
        out = result_to_dict(
            self.scenario,
            m.plan,
            m.metrics,
            executed=m.executed,
            replans=m.replans,
            compact=compact,
        )
        out["outcome"] = m.outcome
        out["log"] = [e.to_dict() for e in m.log]
        if isinstance(self.source, RecordingSource):
            out["measurements"] = list(self.source.records)
            out["camera"] = self.source.summary()
        return out


def run_scenario(
    scenario: Scenario,
    *,
    method: Optional[str] = None,
    nodes: Optional[int] = None,
    certify: bool = True,
    robot: Optional[Robot] = None,
    source: Optional[MeasurementSource] = None,
) -> ScenarioRun:
    """Plan a scenario (open loop) or fly it (closed loop), as its ``controller.mode`` says.

    Parameters
    ----------
    scenario : Scenario
    method : {'direct', 'indirect', 'both'}, optional
        Open loop: overrides ``solver.method`` ('both': the direct plan, certified
        by the indirect one). The closed loop always replans directly.
    nodes : int, optional
        Override of ``solver.nodes``.
    certify : bool, optional
        Open loop with method 'both': cross-check the plan with the indirect
        method (False skips that extra solve; the plan and its metrics are the same).
    robot : Robot, optional
        Closed loop: the robot to fly (default: the scenario's
        :class:`~pursuit_ocp.mission.plant.SimulatedUnicycle`).
    source : MeasurementSource, optional
        Closed loop: where the measurements come from (default: the robot's own),
        e.g. a :class:`~pursuit_ocp.camera.source.FrameSource` replaying frames.

    Returns
    -------
    ScenarioRun
    """
    if scenario.closed_loop:
        mission = run_mission(scenario, robot=robot, nodes=nodes, source=source)
        return ScenarioRun.from_mission(scenario, mission, source)
    method = method or scenario.solver.method
    result = plan(scenario, method="indirect" if method == "indirect" else "direct", nodes=nodes)
    cross = None
    if certify and method == "both" and result.trajectory is not None:
        cross = certify_plan(problem_from_scenario(scenario), result)
    metrics = (
        compute_metrics(result.trajectory, scenario) if result.trajectory is not None else None
    )
    return ScenarioRun(scenario, result, metrics, outcome_of(result, metrics), cross)
