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

The package is layered; each layer imports only the layers before it::

    errors -> scenario -> model -> evaluation -> solvers -> planning -> mission
           -> bridge, ros -> app -> sweeps, compare -> plotting -> testing -> cli

(``tests/test_layers.py`` reads the imports from the source and enforces it.)
This module only re-exports.
"""

from .version import __version__ as __version__
from .errors import (
    CameraError,
    ClusterError,
    KeyFileError,
    LinkError,
    LocatedError,
    PursuitError,
    ScenarioError,
    SolverError,
    StoreError,
    SweepError,
)
from .scenario.config import (
    ControllerConfig,
    IntentConfig,
    Mission,
    Obstacle,
    PIDGains,
    Pursuer,
    RobotConfig,
    ScheduleEntry,
    Scenario,
    SolverConfig,
    Target,
    Weights,
)
from .scenario.loader import check_feasible, load_scenario, scenario_from_dict
from .scenario.motion import Arc, Linear, MotionLaw, Phases, Static, Waypoints
from .model.problem import ProblemData, PursuitProblem, problem_from_scenario
from .model.solution import PlanResult, SolverStats, Trajectory
from .evaluation.metrics import Metrics, compute_metrics
from .evaluation.cost import plan_cost
from .evaluation.results import outcome_of, result_to_dict, write_result_json
from .planning.multistart import plan_direct
from .planning.plan import plan
from .mission.intent import Prediction, predict
from .mission.robot import Robot
from .mission.plant import SimulatedUnicycle
from .mission.loop import MissionResult, run_mission
from . import bridge  # noqa: F401  (registers robot.kind 'udp')
from . import ros  # noqa: F401  (registers robot.kind 'ros'; rclpy only when a node is made)
from .sweeps.spec import load_sweep, sweep_from_dict
from .sweeps.export import pareto_front, sweep_rows, write_csv
from .sweeps.store import ResultStore
from .sweeps.runner import run_sweep
from .sweeps.worker import run_point
from .plotting import plot_pareto, plot_sweep_guideline


__all__ = [
    # errors
    "PursuitError",
    "LocatedError",
    "ScenarioError",
    "SweepError",
    "StoreError",
    "SolverError",
    "LinkError",
    "KeyFileError",
    "ClusterError",
    "CameraError",
    # scenario
    "load_scenario",
    "scenario_from_dict",
    "check_feasible",
    "Scenario",
    "Mission",
    "Pursuer",
    "Weights",
    "Target",
    "Obstacle",
    "SolverConfig",
    "ControllerConfig",
    "IntentConfig",
    "RobotConfig",
    "ScheduleEntry",
    "PIDGains",
    # motion laws
    "MotionLaw",
    "Static",
    "Linear",
    "Arc",
    "Waypoints",
    "Phases",
    # problem and solvers
    "PursuitProblem",
    "ProblemData",
    "problem_from_scenario",
    "plan",
    "plan_direct",
    # results
    "PlanResult",
    "SolverStats",
    "Trajectory",
    "Metrics",
    "compute_metrics",
    "plan_cost",
    "outcome_of",
    "result_to_dict",
    "write_result_json",
    # closed loop
    "run_mission",
    "MissionResult",
    "predict",
    "Prediction",
    "Robot",
    "SimulatedUnicycle",
    # sweeps
    "load_sweep",
    "sweep_from_dict",
    "run_sweep",
    "run_point",
    "ResultStore",
    "sweep_rows",
    "write_csv",
    "pareto_front",
    "plot_sweep_guideline",
    "plot_pareto",
]
