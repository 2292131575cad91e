"""Shrinking-horizon closed loop (``controller.mode: shrinking``, paper Sec. 4.2).

:func:`run_mission` flies a scenario against a :class:`~pursuit_ocp.robot.Robot`
(by default the :class:`~pursuit_ocp.robot.SimulatedUnicycle` of the scenario):

1. At ``t = 0, T_u, 2 T_u, ...`` (``T_u = replan_period``) the target and
   every obstacle are predicted from the camera measurements delivered so
   far (:mod:`pursuit_ocp.intent`; at t = 0 there is one measurement each,
   so the prediction is static -- no velocity is assumed; with
   ``early_replan`` one extra replan is made as soon as the second frame is
   delivered, the first moment a velocity can be estimated), and the problem
   from the robot's pose estimate to the predicted target at T_int is
   solved. The first plan uses the planner's multi-start search; later ones
   are warm-started from the previous plan resampled on the new grid (shifted
   to the new start and end), and if that fails tried once more from
   ``replan_max_starts`` homotopy guesses. A replan whose predicted target end
   is out of reach even at the saturation speed is not attempted.
2. A replan that fails, is not finite, or violates a margin against the
   predicted obstacles is discarded: the previous plan is kept (``fallback``).
3. Between replans the :class:`~pursuit_ocp.robot.PIDTracker` follows the
   current plan sampled at the robot's time, every ``robot.sim_step``; its
   speed command is capped at the velocity barrier of the plan in force (the
   barrier restricts the motion, not only the plan) and saturated by the robot.
4. The horizon shrinks to T_int; with less than ``min_horizon`` left no
   replan is made and the last plan is followed to the end. The mission ends
   at T_int, or earlier at the first time within ``intercept_window`` of
   T_int that the pursuer is inside the interception ball of the *true*
   target (the physical event of contact, judged on ground truth).

Problem repairs, logged when they happen: the barrier is capped at the
robot's saturation speed and raised (up to it) when the predicted target end
is out of reach; an obstacle margin that the start or the predicted target
end already violates (prediction or odometry error) is shrunk to 90 % of
that distance for this replan. Nothing here prints; the log is data.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..scenario import registry
from ..scenario.config import Scenario
from ..planning.initial import Guess, guess_from_path, homotopy_guesses
from .intent import predict
from ..evaluation.metrics import Metrics, compute_metrics, dense_time_grid
from ..planning.multistart import plan_direct, solver_kwargs
from ..model.problem import ProblemData
from ..evaluation.results import outcome_of
from .robot import PIDTracker, Robot, SimulatedUnicycle
from .rules import LOOKAHEAD, adapt_settings, classify_encounter, scheduled_settings
from ..model.solution import PlanResult, SolverStats, Trajectory

__all__ = ["MissionResult", "run_mission", "default_planner", "Planner", "warm_guess"]

#: ``planner(data, initial_guesses=None) -> PlanResult``; None guesses = multi-start.
Planner = Callable[..., PlanResult]

_EPS = 1e-9
#: ``controller.mode``: plan once with the true laws, or fly the shrinking-horizon loop.
MODES = ("open-loop", "shrinking")
registry.register("controller.mode", MODES)
#: A replan may dip below a (predicted) margin between nodes by at most this, m.
MARGIN_TOLERANCE = 2e-3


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
        contract) plus ``horizon_s, warm_start, multistart, cost, v_max, w_b,
        target_end, reason``.
    log : tuple of str
        What happened, one line per event.
    commands : ndarray, shape (n, 3)
        ``(t, v, omega)`` of every applied command (s, m/s, rad/s).
    estimated : ndarray, shape (n, 4)
        ``(t, x, y, theta)`` the robot's pose estimate at every executed sample.
    measurements : dict
        ``(kind, name) -> (times (k,), positions (k, 2))`` delivered by the end.
    metrics : Metrics
        Of ``executed`` against the ground truth.
    outcome : str
        ``ok``, ``margin_violated``, ``missed`` or ``solver_failed``.
    """

    executed: Trajectory
    plan: Optional[PlanResult]
    plans: tuple
    replans: tuple
    log: tuple
    commands: np.ndarray
    estimated: np.ndarray
    measurements: dict
    metrics: Metrics
    outcome: str


def default_planner(scenario: Scenario, nodes: Optional[int] = None) -> Planner:
    """:func:`~pursuit_ocp.planner.plan_direct` with the scenario's solver settings
    (``nodes`` overrides ``solver.nodes``)."""
    kwargs = solver_kwargs(scenario.solver)
    if nodes is not None:
        kwargs["nodes"] = int(nodes)

    def planner(data: ProblemData, initial_guesses=None) -> PlanResult:
        return plan_direct(data, initial_guesses=initial_guesses, **kwargs)
    return planner


def _hold_plan(p: np.ndarray, t0: float, t1: float) -> PlanResult:
    """A stand-in when no plan exists yet: stay at ``p`` (not a success)."""
    traj = Trajectory(t=np.array([t0, t1]), x=np.full(2, p[0]), y=np.full(2, p[1]),
                      v=np.zeros(2), theta=np.zeros(2), piecewise_constant_controls=True)
    return PlanResult(False, "hold", "no plan yet: holding position", "none", traj, math.nan,
                      SolverStats("none", "hold", 0, 0.0, 0.0, 0, 0))


def warm_guess(prev: Trajectory, data: ProblemData, nodes: int) -> Guess:
    """The previous plan on the new grid, shifted to the new start and end."""
    t = np.linspace(data.t0, data.t_final, nodes + 1)
    s = prev.sample(t)
    X = np.vstack([s["x"], s["y"]])
    tau = (t - data.t0) / (data.t_final - data.t0)
    X = X + np.outer(data.start - X[:, 0], 1 - tau) + np.outer(data.target_end() - X[:, -1], tau)
    return guess_from_path(X, (data.t_final - data.t0) / nodes, "warm")


def _reference(traj: Trajectory) -> Trajectory:
    """The plan as a tracking reference: where it stands still (v ~ 0) its heading is
    arbitrary, so the heading of the next moving interval is used (no pointless turns)."""
    moving = traj.v > 1e-3 * max(float(np.max(traj.v)), 1e-9)
    if moving.all() or not moving.any():
        return traj
    idx = np.where(moving, np.arange(traj.v.size), traj.v.size)
    nxt = np.minimum.accumulate(idx[::-1])[::-1]           # next moving index (or n)
    last = int(np.flatnonzero(moving)[-1])
    theta = traj.theta[np.where(nxt < traj.v.size, nxt, last)]
    return Trajectory(t=traj.t, x=traj.x, y=traj.y, v=traj.v, theta=theta,
                      piecewise_constant_controls=traj.piecewise_constant_controls)


def _check(result: PlanResult, data: ProblemData) -> Optional[str]:
    """Why a plan must not be adopted (None if it may)."""
    traj = result.trajectory
    if not result.success or traj is None:
        return f"solver failed ({result.status})"
    arrays = (traj.t, traj.x, traj.y, traj.v, traj.theta)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        return "non-finite values in the plan"
    if np.any(traj.v < -1e-6 * data.v_max) or np.any(traj.v >= data.v_max):
        return "plan speed outside [0, v_max)"
    ends = np.array([[traj.x[0], traj.y[0]], [traj.x[-1], traj.y[-1]]])
    if np.max(np.hypot(*(ends - [data.start, data.target_end()]).T)) > 1e-3 or \
            abs(traj.t[0] - data.t0) > 1e-6 or abs(traj.t[-1] - data.t_final) > 1e-6:
        return "plan does not join the pose to the predicted target end"
    if data.n_obstacles:
        grid = dense_time_grid(traj.t, samples_per_interval=8)
        p = np.column_stack([np.interp(grid, traj.t, traj.x), np.interp(grid, traj.t, traj.y)])
        for i, pos in enumerate(data.obstacle_positions(grid)):
            gap = np.min(np.hypot(*(p - pos).T)) - data.margins[i]
            if gap < -MARGIN_TOLERANCE:
                return f"plan enters the predicted margin of {data.names[i]!r} by {-gap:.3f} m"
    return None


class _Mission:
    """The state of one run of the loop (see :func:`run_mission`)."""

    def __init__(self, scenario: Scenario, robot: Robot, planner: Planner, nodes: int,
                 on_plan: Optional[Callable[[Trajectory, float], None]] = None):
        self.sc, self.robot, self.planner, self.nodes = scenario, robot, planner, nodes
        self.on_plan = on_plan
        self.ctl = scenario.controller
        self.t_int = scenario.mission.t_int
        self.history: dict = {("target", ""): []}
        self.history.update({("obstacle", o.name): [] for o in scenario.obstacles})
        self.log: list[str] = []
        self.replans: list[dict] = []
        self.plans: list[PlanResult] = []
        self.current: Optional[PlanResult] = None
        self.reference: Optional[Trajectory] = None      # what the tracker follows
        self.speed_cap = math.inf             # the barrier of the plan in force, m/s
        self.first_success: Optional[PlanResult] = None

    def note(self, t: float, text: str) -> None:
        self.log.append(f"t={t:7.3f} {text}")

    def collect(self) -> None:
        for m in self.robot.measurements():
            hist = self.history.get((m.kind, m.name))
            if hist is not None and (not hist or m.t > hist[-1][0]):
                hist.append((m.t, np.asarray(m.position, dtype=float)))

    def predictions(self):
        def one(key):
            h = self.history[key]
            return predict([t for t, _ in h], [p for _, p in h], self.ctl.intent)
        return one(("target", "")), tuple(one(("obstacle", o.name)) for o in self.sc.obstacles)

    # -- building the problem -------------------------------------------------
    def problem(self, t: float, start: np.ndarray) -> ProblemData:
        sc, robot = self.sc, self.robot
        target, obstacles = self.predictions()
        settings = scheduled_settings(sc, t)
        margins = np.array([o.margin for o in sc.obstacles]) + self.ctl.margin_inflation
        if self.ctl.adaptive_rules and sc.obstacles:
            settings = self.adapt(t, start, target, obstacles, settings, margins)
        v_max = settings.v_max
        if v_max > robot.max_speed:
            self.note(t, f"v_max {v_max:.3g} capped at the saturation speed "
                         f"{robot.max_speed:.3g} m/s")
            v_max = robot.max_speed
        horizon = self.t_int - t
        end = np.asarray(target(np.array([self.t_int])))[0]
        need = float(np.hypot(*(end - start))) / horizon
        if need >= 0.95 * v_max:
            raised = min(robot.max_speed * 0.999, need / 0.9)
            self.note(t, f"predicted target end needs {need:.3g} m/s: v_max {v_max:.3g} -> "
                         f"{max(raised, v_max):.3g} m/s")
            v_max = max(raised, v_max)
        for i, obs in enumerate(obstacles):
            name = sc.obstacles[i].name
            for when, p in ((t, start), (self.t_int, end)):
                d = float(np.hypot(*(p - np.asarray(obs(np.array([when])))[0])))
                if d <= margins[i] * 1.01:
                    what = "the start" if when == t else "the predicted target end"
                    self.note(t, f"{what} is {d:.3f} m from predicted {name!r}: margin "
                                 f"{margins[i]:.3f} -> {0.9 * d:.3f} m for this replan")
                    margins[i] = 0.9 * d
        return ProblemData(
            start=np.asarray(start, dtype=float), t0=float(t), t_final=float(self.t_int),
            target=target, obstacles=obstacles, margins=margins, w_b=settings.w_b,
            w_d=float(sc.weights.w_d), w_v=float(sc.weights.w_v), v_max=float(v_max),
            names=tuple(o.name for o in sc.obstacles))

    def adapt(self, t, start, target, obstacles, settings, margins):
        tt = np.linspace(t, min(self.t_int, t + LOOKAHEAD), 61)
        if self.current is not None and self.current.trajectory is not None:
            s = self.current.trajectory.sample(tt)
            route = np.column_stack([s["x"], s["y"]])
            vel = np.column_stack([s["v"] * np.cos(s["theta"]), s["v"] * np.sin(s["theta"])])
        else:                               # straight constant-speed route to the target end
            end = np.asarray(target(np.array([self.t_int])))[0]
            u = (end - start) / (self.t_int - t)
            route = start + np.outer(tt - t, u)
            vel = np.tile(u, (tt.size, 1))
        encounters = [classify_encounter(o.name, tt, route, vel, obs, margins[i])
                      for i, (o, obs) in enumerate(zip(self.sc.obstacles, obstacles))]
        adapted, decisions = adapt_settings(settings, encounters, self.robot.max_speed)
        for line in decisions:
            self.note(t, "rules: " + line)
        return adapted

    # -- one replan -----------------------------------------------------------
    def replan(self, t: float) -> None:
        start = self.robot.pose()[:2]
        data = self.problem(t, start)
        nodes = self.nodes
        attempts = []                       # (kind, () -> initial guesses), built lazily
        if self.current is not None and self.current.success:
            prev = self.current.trajectory
            attempts.append(("warm", lambda: (warm_guess(prev, data, nodes),)))
            attempts.append(("multistart", lambda: tuple(homotopy_guesses(
                data, nodes, max_starts=self.ctl.replan_max_starts))))
        else:                               # the planner's own (full) multi-start search
            attempts.append(("multistart", lambda: None))
        need = float(np.hypot(*(data.target_end() - data.start))) / (data.t_final - data.t0)
        if need >= data.v_max:              # no solve can succeed: do not spend the time
            attempts = []
        entry = {"t": float(t), "solve_time_s": 0.0, "status": "", "iterations": 0,
                 "fallback": True, "horizon_s": float(self.t_int - t), "warm_start": False,
                 "multistart": False, "cost": None, "v_max": float(data.v_max),
                 "w_b": {n: float(w) for n, w in zip(data.names, data.w_b)},
                 "margins": {n: float(d) for n, d in zip(data.names, data.margins)},
                 "target_end": data.target_end().tolist(), "reason": ""}
        adopted, in_force = None, self.reference
        if not attempts:
            entry.update(status="unreachable", reason=f"the predicted target end needs "
                                                      f"{need:.3g} m/s > v_max")
            self.note(t, f"replan skipped: {entry['reason']}")
        for kind, guesses in attempts:
            wall = time.perf_counter()
            try:
                result = self.planner(data, initial_guesses=guesses())
                why = _check(result, data)
            except Exception as exc:        # a broken planner must not end the mission
                result, why = None, f"planner raised {type(exc).__name__}: {exc}"
            entry["solve_time_s"] += (result.stats.solve_time_s if result is not None
                                      else time.perf_counter() - wall)
            entry["iterations"] += int(result.stats.iterations) if result is not None else 0
            entry["status"] = result.status if result is not None else "exception"
            entry["warm_start" if kind == "warm" else "multistart"] = True
            if why is None:
                adopted = result
                break
            entry["reason"] = f"{kind}: {why}"
            self.note(t, f"replan ({kind}) rejected: {why}")
        if adopted is not None:
            entry.update(fallback=False, cost=float(adopted.cost), reason="")
            self.current, self.speed_cap = adopted, float(data.v_max)
            self.reference = _reference(adopted.trajectory)
            self.plans.append(adopted)
            if self.first_success is None:
                self.first_success = adopted
            self.note(t, f"replan adopted ({'warm' if not entry['multistart'] else 'multi-start'}"
                         f", {entry['iterations']} it, {entry['solve_time_s'] * 1e3:.0f} ms, "
                         f"J {adopted.cost:.4g}, horizon {self.t_int - t:.2f} s)")
        else:
            if self.current is None:
                self.current, self.speed_cap = _hold_plan(start, t, self.t_int), 0.0
                self.reference = self.current.trajectory
                self.note(t, "no plan could be produced: holding position")
            else:
                self.note(t, "keeping the previous plan (fallback)")
        self.replans.append(entry)
        if self.on_plan is not None and self.reference is not in_force:   # state complete first
            self.on_plan(self.reference, self.speed_cap)

    # -- the loop ---------------------------------------------------------------
    def run(self) -> MissionResult:
        robot, ctl, sc = self.robot, self.ctl, self.sc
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
            early = (ctl.early_replan and len(self.replans) == 1 and t < next_replan - _EPS
                     and len(self.history[("target", "")]) >= 2)
            if early:                       # the first velocity estimate is available
                self.note(t, "second camera frame in: early replan")
                self.replan(t)
            elif t >= next_replan - _EPS:
                if self.current is None or self.t_int - t >= ctl.min_horizon:
                    self.replan(t)
                    next_replan = t + ctl.replan_period
                else:
                    self.note(t, f"{self.t_int - t:.3f} s left (< min_horizon "
                                 f"{ctl.min_horizon:g} s): following the last plan to the end")
                    next_replan = math.inf
            ref = self.reference.sample(t)
            v_cmd, w_cmd = tracker(robot.pose(), ref, dt)
            cmd = robot.command(min(v_cmd, self.speed_cap), w_cmd)
            commands.append((t, *cmd))
            robot.advance(min(dt, self.t_int - t))
            self.collect()
            state = robot.true_state()
            samples.append((robot.time, *state))
            estimated.append((robot.time, *robot.pose()))
            tn = robot.time
            if tn >= self.t_int - ctl.intercept_window - _EPS:
                miss = float(np.hypot(*(state[:2] - truth.position(tn))))
                if miss <= sc.mission.intercept_radius:
                    ended = tn
                    self.note(tn, f"intercepted: {miss:.3f} m from the true target")
                    break
        if ended is None:
            self.note(robot.time, "reached T_int")
        return self.result(np.array(samples), np.array(estimated), np.array(commands))

    def result(self, samples, estimated, commands) -> MissionResult:
        keep = np.concatenate([[True], np.diff(samples[:, 0]) > _EPS])
        samples, estimated = samples[keep], estimated[keep]
        executed = Trajectory(t=samples[:, 0], x=samples[:, 1], y=samples[:, 2],
                              v=samples[:, 4], theta=samples[:, 3])
        metrics = compute_metrics(executed, self.sc)
        outcome = outcome_of(self.first_success, metrics)
        self.note(executed.t[-1], f"outcome {outcome}: final miss {metrics.final_miss:.3f} m, "
                                  f"{sum(r['fallback'] for r in self.replans)} fallbacks in "
                                  f"{len(self.replans)} replans")
        meas = {k: (np.array([t for t, _ in h]), np.array([p for _, p in h]).reshape(-1, 2))
                for k, h in self.history.items()}
        return MissionResult(
            executed=executed, plan=self.first_success, plans=tuple(self.plans),
            replans=tuple(self.replans), log=tuple(self.log), commands=commands.reshape(-1, 3),
            estimated=estimated, measurements=meas, metrics=metrics, outcome=outcome)


def run_mission(scenario: Scenario, *, robot: Optional[Robot] = None,
                planner: Optional[Planner] = None, nodes: Optional[int] = None,
                on_plan: Optional[Callable[[Trajectory, float], None]] = None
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
        :class:`~pursuit_ocp.initial.Guess` for a warm start. Default:
        :func:`default_planner`. This is the hook tests use to inject
        failures; an exception it raises counts as a failed replan.
    nodes : int, optional
        Override of ``solver.nodes`` (the N of every plan and warm start).
    on_plan : callable, optional
        ``on_plan(reference, speed_cap)`` whenever the plan in force changes
        (a plan is adopted, or the stand-in that holds position when none
        could be made yet): the trajectory the tracker follows from now on
        (its time grid starts at the replan time) and the speed cap, m/s.
        The UDP bridge sends it to the robot.

    Returns
    -------
    MissionResult
    """
    robot = SimulatedUnicycle.from_scenario(scenario) if robot is None else robot
    nodes = scenario.solver.nodes if nodes is None else int(nodes)
    planner = default_planner(scenario, nodes) if planner is None else planner
    return _Mission(scenario, robot, planner, nodes, on_plan).run()
