"""Shrinking-horizon closed loop (``controller.mode: shrinking``, paper Sec. 4.2).

:func:`run_mission` flies a scenario against a :class:`~pursuit_ocp.mission.robot.Robot`
(by default the :class:`~pursuit_ocp.mission.plant.SimulatedUnicycle` of the scenario):

1. At ``t = 0, T_u, 2 T_u, ...`` (``T_u = replan_period``) the target and
   every obstacle are predicted from the camera measurements delivered so
   far (:mod:`pursuit_ocp.mission.intent`; at t = 0 there is one measurement each,
   so the prediction is static -- no velocity is assumed -- unless
   ``controller.lead_in_frames`` were captured before t = 0; with
   ``early_replan`` one extra replan is made as soon as the next frame is
   delivered, the first moment a velocity can be estimated), and the problem
   from the robot's pose estimate to the predicted target at T_int is
   solved. The first plan uses the planner's multi-start search; later ones
   are warm-started from the previous plan resampled on the new grid (shifted
   to the new start and end), and if that fails tried once more from
   ``replan_max_starts`` homotopy guesses. A replan whose predicted target end
   is out of reach even at the saturation speed is not attempted.
2. A replan that fails, is not finite, or violates a margin against the
   predicted obstacles is discarded: the previous plan is kept (``fallback``).
3. Between replans the :class:`~pursuit_ocp.mission.robot.PIDTracker` follows the
   current plan sampled at the robot's time, every ``robot.sim_step``; its
   speed command is capped at the velocity barrier of the plan in force (the
   barrier restricts the motion, not only the plan) and saturated by the robot.
4. The horizon shrinks to T_int; with less than ``min_horizon`` left no
   replan is made and the last plan is followed to the end. The mission ends
   at T_int, or earlier at the first time within ``intercept_window`` of
   T_int that the pursuer is inside the interception ball of the *true*
   target (the physical event of contact, judged on ground truth).

Measurements come from a :class:`~pursuit_ocp.mission.sources.MeasurementSource`
(default: the robot's own camera); an object without a new measurement for more
than ``controller.stale_after`` is logged ``stale`` (and ``seen again`` when one
arrives) and predicted on from its history. With ``controller.region_of_interest``
objects outside it are not measured (``roi-enter:`` / ``roi-exit:`` lines), and an
obstacle is in the plan from its first measurement until it goes stale
(:mod:`~pursuit_ocp.mission.sensing`).

Problem adjustments, logged when they happen: the barrier is capped at the
robot's saturation speed and raised (up to it) when the predicted target end
is far; margins are never shrunk to make a replan feasible (a start inside a
margin is a recovery, a target end inside one or out of reach moves the plan's
end: :mod:`~pursuit_ocp.mission.recovery`). Replans run on the camera frames:
the schedule restarts at the early replan, and in the last stretch every new
target frame is replanned on (``controller.terminal_replans``); a replan that ran
out of its deadline without a plan is retried at the next target frame (logged
``retry``), not a whole ``replan_period`` later. Nothing here prints; the log is data.

The pieces: :mod:`~pursuit_ocp.mission.history` (measurements and predictions),
:mod:`~pursuit_ocp.mission.replan` (the problem, the replan policy, the acceptance
check); this module is the loop (tracking, replan timing, interception, outcome).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Optional

import numpy as np

from ..evaluation.metrics import Metrics, compute_metrics
from ..evaluation.results import outcome_of
from ..evaluation.tracking import tracking_metrics
from ..model.solution import FloatArray, PlanResult, Trajectory
from ..planning.plan import Planner, default_planner
from ..scenario import registry
from ..scenario.config import Scenario
from .events import LogEntry, Note
from .history import TARGET, MeasurementHistory
from .plant import SimulatedUnicycle
from .foresight import Foresight
from .replan import Replanner
from .guard import SafeCommands
from .sensing import RegionFilter, describe_object
from .robot import PIDTracker, Robot
from .sources import MeasurementSource, RobotCamera

__all__ = ["MissionResult", "run_mission", "MODES"]

_EPS = 1e-9
#: ``controller.mode``: plan once with the true laws, or fly the shrinking-horizon loop.
MODES = ("open-loop", "shrinking")
registry.register("controller.mode", MODES)


@dataclass(frozen=True)
class MissionResult:
    """Everything a closed-loop mission produced.

    Attributes
    ----------
    executed : Trajectory
        True robot samples every control step (``piecewise_constant_controls``
        False): t (s), x, y (m), v (m/s), theta (rad).
    plan : PlanResult or None
        The first successful plan (normally the full-horizon plan at t = 0).
    plans : tuple of PlanResult
        Every plan that was adopted, in order (their trajectories start at
        their replan times).
    replans : tuple of dict
        One per replan: ``t, solve_time_s, status, iterations, fallback`` (the
        contract) plus ``replan_time_s`` (the whole replan from the prediction to the
        checks, s, build excluded), ``build_time_s``, ``deadline`` (it ran out of
        ``controller.replan_budget``), ``budget_s`` (its budget, s; grown after replans
        that adopted nothing), ``work_units`` (spent on the budget; None without one),
        ``horizon_s, warm_start, multistart, cost, v_max, w_b,
        margins, target_end, reason`` and the viewer's ``plan, adopted,
        rejected_plan, predicted``
        (:func:`~pursuit_ocp.mission.replan.replan_details`).
    log : tuple of LogEntry
        What happened, one entry per event ({t, kind, text, ...data};
        :data:`~pursuit_ocp.mission.events.LOG_KINDS`).
    commands : ndarray, shape (n, 3)
        ``(t, v, omega)`` of every applied command (s, m/s, rad/s).
    estimated : ndarray, shape (n, 4)
        ``(t, x, y, theta)`` the robot's pose estimate at every executed sample.
    measurements : dict
        ``(kind, name) -> (times (k,), positions (k, 2))`` delivered by the end.
    metrics : Metrics
        Of ``executed`` against the ground truth.
    outcome : str
        ``ok``, ``margin_violated``, ``missed`` or ``solver_failed`` (no plan was ever
        adopted; a mission that flew only unconverged feasible iterates is judged by what
        it flew).
    """

    executed: Trajectory
    plan: Optional[PlanResult]
    plans: tuple[PlanResult, ...]
    replans: tuple[dict[str, Any], ...]
    log: tuple[LogEntry, ...]
    commands: FloatArray
    estimated: FloatArray
    measurements: dict[tuple[str, str], tuple[FloatArray, FloatArray]]
    metrics: Metrics
    outcome: str


class _Mission:
    """The state of one run of the loop (see :func:`run_mission`)."""

    def __init__(
        self,
        scenario: Scenario,
        robot: Robot,
        planner: Planner,
        nodes: int,
        on_plan: Optional[Callable[[Trajectory, float], None]] = None,
        source: Optional[MeasurementSource] = None,
    ):
        self.sc, self.robot, self.on_plan = scenario, robot, on_plan
        self.source = RobotCamera(robot) if source is None else source
        self._stale: set[tuple[str, str]] = set()
        self.ctl = scenario.controller
        self.t_int = scenario.mission.t_int
        self.history = MeasurementHistory([o.name for o in scenario.obstacles])
        self.foresight = Foresight(scenario, self.history)
        self.replanner = Replanner(scenario, planner, nodes, robot.max_speed, robot.tracks_plans)
        self.sensing = RegionFilter(
            scenario.controller.region_of_interest, scenario.controller.stale_after
        )
        self.log: list[LogEntry] = []
        self.guard = (
            SafeCommands(
                scenario,
                robot,
                self.foresight,
                self.sensing,
                self.history,
                self.note,
                on_escape=self._escape,
            )
            if self.ctl.safety_filter
            else None
        )
        self.speed = 0.0  # the last applied speed command, m/s
        self._frames_planned = 0  # target frames the newest plan was made from

    def _escape(self, plan: Trajectory, speed_cap: float) -> None:
        """The safety layer's escape becomes the plan in force until the next replan (a robot
        that tracks plans itself gets it through ``on_plan``)."""
        self.replanner.reference = plan
        if self.on_plan is not None:
            self.on_plan(plan, speed_cap)

    def note(self, t: float, note: Note) -> None:
        self.log.append(LogEntry.stamp(t, note))

    def collect(self) -> None:
        """Take the source's new measurements; log objects going stale and coming back."""
        t = self.robot.time
        taken, notes = self.sensing.admit(self.source.take(t), self.robot.pose()[:2], t)
        for note in notes:
            self.note(t, note)
        self.history.collect(taken)
        self.foresight.update()
        limit, region = self.ctl.stale_after, self.ctl.region_of_interest is not None
        for key in self.history.keys():
            if not self.sensing.watched(key, self.history):
                continue
            last = self.history.last_time(*key)
            age = t - (last if math.isfinite(last) else 0.0)
            what = describe_object(key)
            if key not in self._stale and age > limit + _EPS:
                self._stale.add(key)
                then = (
                    "it leaves the plan until seen again"
                    if region and key != TARGET
                    else "predicting on from its history"
                )
                text = (
                    f"stale: {what} unseen for {age:.2f} s (> controller.stale_after "
                    f"{limit:g} s); {then}"
                )
                self.note(t, Note("stale", text, {"object": key[0], "name": key[1], "age": age}))
            elif key in self._stale and age <= limit + _EPS:
                self._stale.discard(key)
                self.note(
                    t, Note("seen-again", f"seen again: {what}", {"object": key[0], "name": key[1]})
                )

    def replan(self, t: float) -> None:
        """One replan from the pose estimate; ``on_plan`` once the state is complete.
        Its time (budget, ``replan_time_s``) counts from before the prediction."""
        started = time.perf_counter()
        rp = self.replanner
        start, heading = self.robot.pose()[:2], self.robot.pose()[2]
        velocity = self.speed * np.array([math.cos(heading), math.sin(heading)])
        names = [o.name for o in self.sc.obstacles]
        active = self.sensing.in_plan(self.history, names, t)
        target, obstacles = self.foresight.predictions(only=active)
        self._frames_planned = self.history.count(*TARGET)
        spreads = self.foresight.spreads(only=active)
        in_force = rp.reference
        for note in rp.replan(
            t,
            start,
            target,
            obstacles,
            active=active,
            spreads=spreads,
            velocity=velocity,
            started=started,
        ):
            self.note(t, note)
        reference = rp.reference  # never None after a replan
        if self.on_plan is not None and reference is not None and reference is not in_force:
            self.on_plan(reference, rp.speed_cap)

    def replan_if_due(self, t: float, next_replan: float) -> float:
        """Replan when it is time (or early, at the first new frame); the next replan time."""
        ctl = self.ctl
        early = (  # the first frame since the first plan's is in
            ctl.early_replan
            and self.replanner.count == 1
            and t < next_replan - _EPS
            and self.history.count(*TARGET) > self._frames_planned
        )
        if early:  # a velocity estimate (or a better one), and the schedule meets the frames
            self.note(t, Note("early-replan", "first new camera frame in: early replan"))
            self.replan(t)
            if ctl.terminal_replans:  # the schedule follows the frames from here on
                next_replan = t + ctl.replan_period
        elif t >= next_replan - _EPS or self._terminal_frame(t, next_replan):
            if self.replanner.current is None or self.t_int - t >= ctl.min_horizon:
                self.replan(t)
                next_replan = t + ctl.replan_period
            else:
                text = (
                    f"{self.t_int - t:.3f} s left (< min_horizon "
                    f"{ctl.min_horizon:g} s): following the last plan to the end"
                )
                self.note(t, Note("final", text))
                next_replan = math.inf
        elif self._retry_frame(t):
            self.note(t, Note("retry", "new target frame after a missed deadline: replan again"))
            self.replan(t)
            next_replan = t + ctl.replan_period  # the schedule follows the retry
        return next_replan

    def _retry_frame(self, t: float) -> bool:
        """The last replan ran out of its deadline and adopted nothing, or a plan not yet
        converged (``DirectPlan.interior``), and a new target frame has come since (with at
        least ``min_horizon`` left): replan on it."""
        last, current = self.replanner.last, self.replanner.current
        unconverged = current is not None and not current.success
        return (
            last is not None
            and last["deadline"]
            and (last["fallback"] or unconverged)
            and self.t_int - t >= self.ctl.min_horizon
            and self.history.count(*TARGET) > self._frames_planned
        )

    def _terminal_frame(self, t: float, next_replan: float) -> bool:
        """A new target frame in the last stretch, where the schedule has no replan left
        (the next one would fall within ``min_horizon`` of T_int): replan on it."""
        ctl = self.ctl
        return (
            ctl.terminal_replans
            and self.t_int - next_replan < ctl.min_horizon - _EPS
            and self.t_int - t >= ctl.min_horizon
            and self.history.count(*TARGET) > self._frames_planned
        )

    def run(self) -> MissionResult:
        robot, sc, rp = self.robot, self.sc, self.replanner
        dt = sc.robot.sim_step
        tracker = PIDTracker(sc.robot.pid, robot.max_speed, robot.max_turn_rate)
        truth = sc.target.motion
        self.collect()
        samples = [(robot.time, *robot.true_state())]
        estimated = [(robot.time, *robot.pose())]
        commands = []
        next_replan, ended = robot.time, None
        while robot.time < self.t_int - _EPS:
            t = robot.time
            next_replan = self.replan_if_due(t, next_replan)
            assert rp.reference is not None  # the first replan (at next_replan = t) set it
            ref = rp.reference.sample(t)
            v_cmd, w_cmd = tracker(robot.pose(), ref, dt)
            wanted = robot.saturate(min(v_cmd, rp.speed_cap), w_cmd)
            if self.guard is not None:
                wanted = self.guard(t, wanted, dt)
            cmd = robot.command(*wanted)
            commands.append((t, *cmd))
            self.speed = cmd[0]
            robot.advance(min(dt, self.t_int - t))
            self.collect()
            state = robot.true_state()
            samples.append((robot.time, *state))
            estimated.append((robot.time, *robot.pose()))
            tn = robot.time
            if tn >= self.t_int - self.ctl.intercept_window - _EPS:
                miss = float(np.hypot(*(state[:2] - truth.position(tn))))
                if miss <= sc.mission.intercept_radius:
                    ended = tn
                    text = f"intercepted: {miss:.3f} m from the true target"
                    self.note(tn, Note("intercepted", text, {"miss": miss}))
                    break
        if ended is None:
            self.note(robot.time, Note("end", "reached T_int"))
        rp.call.close()
        return self.result(np.array(samples), np.array(estimated), np.array(commands))

    def result(
        self, samples: FloatArray, estimated: FloatArray, commands: FloatArray
    ) -> MissionResult:
        rp = self.replanner
        keep = np.concatenate([[True], np.diff(samples[:, 0]) > _EPS])
        samples, estimated = samples[keep], estimated[keep]
        executed = Trajectory(
            t=samples[:, 0], x=samples[:, 1], y=samples[:, 2], v=samples[:, 4], theta=samples[:, 3]
        )
        metrics = replace(
            compute_metrics(executed, self.sc),
            **tracking_metrics(executed, rp.plans, commands, self.robot.max_turn_rate),
        )
        outcome = outcome_of(rp.first_success, metrics, flown=bool(rp.plans))
        fallbacks = sum(r["fallback"] for r in rp.replans)
        text = (
            f"outcome {outcome}: final miss {metrics.final_miss:.3f} m, "
            f"{fallbacks} fallbacks in {len(rp.replans)} replans"
        )
        data = {"outcome": outcome, "final_miss": float(metrics.final_miss)}
        self.note(executed.t[-1], Note("outcome", text, data))
        return MissionResult(
            executed=executed,
            plan=rp.first_success,
            plans=tuple(rp.plans),
            replans=tuple(rp.replans),
            log=tuple(self.log),
            commands=commands.reshape(-1, 3),
            estimated=estimated,
            measurements=self.history.as_arrays(),
            metrics=metrics,
            outcome=outcome,
        )


def run_mission(
    scenario: Scenario,
    *,
    robot: Optional[Robot] = None,
    planner: Optional[Planner] = None,
    nodes: Optional[int] = None,
    on_plan: Optional[Callable[[Trajectory, float], None]] = None,
    source: Optional[MeasurementSource] = None,
) -> MissionResult:
    """Fly a scenario closed loop with the shrinking-horizon controller.

    Parameters
    ----------
    scenario : Scenario
        Any mode; the controller and robot sections give the settings.
    robot : Robot, optional
        Default: ``SimulatedUnicycle.from_scenario(scenario)``.
    planner : callable, optional
        ``planner(data: ProblemData, initial_guesses=None) -> PlanResult``;
        ``initial_guesses`` None asks for the multi-start search, a tuple of
        :class:`~pursuit_ocp.planning.initial.Guess` for a warm start. Default:
        :func:`~pursuit_ocp.planning.plan.default_planner`. This is the hook tests use to inject
        failures; an exception it raises counts as a failed replan.
    nodes : int, optional
        Override of ``solver.nodes`` (the N of every plan and warm start).
    on_plan : callable, optional
        ``on_plan(reference, speed_cap)`` whenever the plan in force changes
        (a plan is adopted, or the stand-in that holds position when none
        could be made yet): the trajectory the tracker follows from now on
        (its time grid starts at the replan time) and the speed cap, m/s.
        The UDP bridge sends it to the robot.
    source : MeasurementSource, optional
        Where the target and obstacle measurements come from
        (:mod:`pursuit_ocp.mission.sources`); default: the robot's own
        (``robot.measurements()``). The frame and live sources of
        :mod:`pursuit_ocp.camera` read ArUco markers in images.

    Returns
    -------
    MissionResult
    """
    robot = SimulatedUnicycle.from_scenario(scenario) if robot is None else robot
    nodes = scenario.solver.nodes if nodes is None else int(nodes)
    planner = default_planner(scenario, nodes) if planner is None else planner
    return _Mission(scenario, robot, planner, nodes, on_plan, source).run()
