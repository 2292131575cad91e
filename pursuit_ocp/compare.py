"""The log-barrier planner against the benchmarks of Sec. 5.3, closed loop.

Every method flies the same scenario in the same shrinking-horizon loop
(:func:`~pursuit_ocp.mission.loop.run_mission`) with the same simulated robot and
seed, hence the same camera measurements and intent predictions at the same
replan times; only the planner differs (:mod:`pursuit_ocp.planning.baselines`). An
open-loop scenario is flown with ``controller.mode: shrinking`` and its other
controller defaults, and with the robot's saturation speed raised to the
scenario's ``v_max`` if it is lower (the scenario was written for an ideal
pursuer). Exit codes as ``pursuit-solve``, from the worst outcome over the
methods: 0 all ``ok``, 1 some ``margin_violated``/``missed``, 3 some
``solver_failed``, 2 bad input (one line on stderr).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

import numpy as np

from .planning.baselines import METHODS, heading_reversals, make_planner
from .scenario.config import Scenario
from .mission.loop import MissionResult, run_mission
from .evaluation.results import CONTRACT_VERSION, EXIT_CODES, compact_replans, trajectory_to_dict
from .model.solution import Trajectory
from .version import __version__
from .planning.plan import Planner

__all__ = [
    "Comfort",
    "comfort_metrics",
    "MethodRun",
    "Comparison",
    "closed_loop_scenario",
    "compare",
]

#: Turn rates at or below this are not counted in ``heading_reversals``, rad/s.
REVERSAL_THRESHOLD = 0.1


@dataclass(frozen=True)
class Comfort:
    """Comfort metrics of an executed trajectory (the paper's Fig. 11 c-d).

    Attributes
    ----------
    peak_angular_rate : float
        ``max |omega|``, rad/s.
    rms_acceleration : float
        ``sqrt(mean_t (v_dot^2 + (v omega)^2))``: longitudinal and lateral
        (centripetal) acceleration together, m/s^2.
    heading_reversals : int
        Sign changes of ``omega`` among samples with ``|omega| >`` :data:`REVERSAL_THRESHOLD`.
    """

    peak_angular_rate: float
    rms_acceleration: float
    heading_reversals: int

    def to_dict(self) -> dict:
        """The three keys as plain floats / int (merged into the JSON ``metrics``)."""
        return {
            "peak_angular_rate": float(self.peak_angular_rate),
            "rms_acceleration": float(self.rms_acceleration),
            "heading_reversals": int(self.heading_reversals),
        }


def comfort_metrics(executed: Trajectory, threshold: float = REVERSAL_THRESHOLD) -> Comfort:
    """:class:`Comfort` of a robot log by finite differences between its samples.

    ``omega_k = (theta_{k+1} - theta_k) / dt_k`` (headings unwrapped),
    ``v_dot_k = (v_{k+1} - v_k) / dt_k`` and ``v`` at the interval's midpoint;
    the mean is weighted by ``dt_k``.
    """
    t, v = executed.t, executed.v
    dt = np.diff(t)
    omega = np.diff(np.unwrap(executed.theta)) / dt
    a2 = (np.diff(v) / dt) ** 2 + (0.5 * (v[1:] + v[:-1]) * omega) ** 2
    return Comfort(
        peak_angular_rate=float(np.max(np.abs(omega))),
        rms_acceleration=math.sqrt(float(np.sum(a2 * dt) / (t[-1] - t[0]))),
        heading_reversals=heading_reversals(t, executed.theta, threshold),
    )


@dataclass(frozen=True)
class MethodRun:
    """One method's closed-loop mission and its comfort metrics."""

    method: str
    mission: MissionResult
    comfort: Comfort

    def to_dict(self, compact: bool = False) -> dict:
        """``{'outcome', 'executed', 'metrics', 'replans', 'message'}``; ``metrics`` are
        the contract's plus the comfort keys; ``compact`` leaves each replan's plan and
        predictions out of ``replans``."""
        m = self.mission
        return {
            "outcome": m.outcome,
            "executed": trajectory_to_dict(m.executed),
            "metrics": {**m.metrics.to_dict(), **self.comfort.to_dict()},
            "replans": compact_replans(m.replans) if compact else list(m.replans),
            "message": m.plan.message if m.plan is not None else "no plan was adopted",
        }


@dataclass(frozen=True)
class Comparison:
    """All methods on one scenario.

    Attributes
    ----------
    scenario : Scenario
        As flown (closed loop).
    runs : Mapping[str, MethodRun]
        In the order run.
    """

    scenario: Scenario
    runs: Mapping[str, MethodRun]

    @property
    def outcome_code(self) -> int:
        """The worst exit code of the methods' outcomes (0, 1 or 3)."""
        return max((EXIT_CODES[r.mission.outcome] for r in self.runs.values()), default=0)

    def to_dict(self, compact: bool = False) -> dict:
        """The ``--json`` object: ``{'contract', 'pursuit_ocp_version', 'scenario', 'mode',
        'robot_seed', 'methods'}`` (``compact``: see :meth:`MethodRun.to_dict`)."""
        return {
            "contract": CONTRACT_VERSION,
            "pursuit_ocp_version": __version__,
            "scenario": self.scenario.name,
            "mode": self.scenario.controller.mode,
            "robot_seed": self.scenario.robot.seed,
            "methods": {k: r.to_dict(compact) for k, r in self.runs.items()},
        }

    def table(self) -> str:
        """A fixed-width text table, one row per method."""
        head = (
            f"{'method':<17} {'outcome':<15} {'RMSTE':>6} {'CE':>7} {'PV':>5} {'MSM':>6} "
            f"{'miss':>6} {'peak w':>6} {'rms a':>6} {'rev':>4} {'fallb':>6}"
        )
        rows = [head, "-" * len(head)]
        for name, r in self.runs.items():
            m, c = r.mission.metrics, r.comfort
            msm = min(m.msm.values(), default=math.nan)
            fb = sum(e["fallback"] for e in r.mission.replans)
            rows.append(
                f"{name:<17} {r.mission.outcome:<15} {m.rmste:6.3f} {m.ce:7.3f} "
                f"{m.pv:5.2f} {msm:6.3f} {m.final_miss:6.3f} {c.peak_angular_rate:6.2f} "
                f"{c.rms_acceleration:6.2f} {c.heading_reversals:4d} "
                f"{fb:>2}/{len(r.mission.replans):<3}"
            )
        return "\n".join(rows)


def closed_loop_scenario(scenario: Scenario, seed: Optional[int] = None) -> Scenario:
    """The scenario as ``pursuit-compare`` flies it (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    seed : int, optional
        Override of ``robot.seed``.
    """
    robot = scenario.robot if seed is None else dataclasses.replace(scenario.robot, seed=seed)
    if not scenario.closed_loop:
        scenario = dataclasses.replace(
            scenario, controller=dataclasses.replace(scenario.controller, mode="shrinking")
        )
        robot = dataclasses.replace(robot, max_speed=max(robot.max_speed, scenario.pursuer.v_max))
    return dataclasses.replace(scenario, robot=robot)


def compare(
    scenario: Scenario,
    methods: Sequence[str] = METHODS,
    *,
    params: Optional[Mapping[str, dict]] = None,
    planners: Optional[Mapping[str, Planner]] = None,
) -> Comparison:
    """Fly every method closed loop on the same scenario, robot seed and predictions.

    Parameters
    ----------
    scenario : Scenario
        Converted by :func:`closed_loop_scenario` first.
    methods : sequence of str
        Names from :data:`~pursuit_ocp.planning.baselines.METHODS`, or keys of ``planners``.
    params : mapping, optional
        ``method -> keyword arguments`` of :func:`~pursuit_ocp.planning.baselines.make_planner`.
    planners : mapping, optional
        ``name -> planner``: your own planners (the
        :data:`~pursuit_ocp.planning.plan.Planner` interface), compared alongside.

    Returns
    -------
    Comparison
    """
    sc = closed_loop_scenario(scenario)
    params, planners = dict(params or {}), dict(planners or {})
    runs = {}
    for name in methods:
        planner = planners.get(name) or make_planner(name, sc, **params.get(name, {}))
        mission = run_mission(sc, planner=planner)
        runs[name] = MethodRun(name, mission, comfort_metrics(mission.executed))
    return Comparison(sc, runs)
