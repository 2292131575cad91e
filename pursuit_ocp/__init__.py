"""pursuit_ocp: intent-aware pursuit planning with a log-barrier optimal control problem.

The public API, in the order data flows through it::

    scenario = load_scenario("scenarios/ex2a-transverse.yaml")   # or scenario_from_dict({...})
    result = plan(scenario)                                       # PlanResult
    state = result.sample([0.0, 2.5])                             # dict of arrays
    metrics = compute_metrics(result.trajectory, scenario)
    write_result_json(result_to_dict(scenario, result, metrics), "out.json")

Closed loop (``controller.mode: shrinking``)::

    mission = run_mission(scenario)          # MissionResult: executed, replans, log, metrics

Lower-level pieces: :class:`ProblemData` (one numeric instance, e.g. with
predicted trajectories) solved by :func:`plan_direct`; the symbolic
:class:`PursuitProblem` that both solvers use; :func:`predict` (intent from
measurements) and the :class:`Robot` interface with its simulation
:class:`SimulatedUnicycle`.
"""
from .config import (ControllerConfig, IntentConfig, Mission, Obstacle, PIDGains, Pursuer,
                     RobotConfig, ScheduleEntry, Scenario, SolverConfig, Target, Weights)
from .controller import MissionResult, run_mission
from .intent import Prediction, predict
from .loader import ScenarioError, check_feasible, load_scenario, scenario_from_dict
from .metrics import Metrics, compute_metrics, plan_cost
from .motion import Arc, Linear, MotionLaw, Phases, Static, Waypoints
from .planner import plan, plan_direct
from .problem import ProblemData, PursuitProblem, problem_from_scenario
from .robot import Robot, SimulatedUnicycle
from .results import outcome_of, result_to_dict, write_result_json
from .solution import PlanResult, SolverStats, Trajectory

__version__ = "0.1.0"

__all__ = [
    # scenario
    "load_scenario", "scenario_from_dict", "check_feasible", "ScenarioError",
    "Scenario", "Mission", "Pursuer", "Weights", "Target", "Obstacle", "SolverConfig",
    "ControllerConfig", "IntentConfig", "RobotConfig", "ScheduleEntry", "PIDGains",
    # motion laws
    "MotionLaw", "Static", "Linear", "Arc", "Waypoints", "Phases",
    # problem and solvers
    "PursuitProblem", "ProblemData", "problem_from_scenario", "plan", "plan_direct",
    # results
    "PlanResult", "SolverStats", "Trajectory", "Metrics", "compute_metrics", "plan_cost",
    "outcome_of", "result_to_dict", "write_result_json",
    # closed loop
    "run_mission", "MissionResult", "predict", "Prediction", "Robot", "SimulatedUnicycle",
]
