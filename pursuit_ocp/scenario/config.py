"""Frozen configuration records of a scenario.

These are plain data. They are built and validated by
:mod:`pursuit_ocp.scenario.loader` (from a YAML file or a dict), so code that
receives a :class:`Scenario` can trust every field; no defaults are mutable
and nothing here reads files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

from .camera_config import CameraConfig, CameraMarkers
from .motion import MotionLaw
from .region import RegionOfInterest
from .shapes import Shape

__all__ = [
    "Mission",
    "Pursuer",
    "Weights",
    "Target",
    "Obstacle",
    "SolverConfig",
    "IntentConfig",
    "ScheduleEntry",
    "ControllerConfig",
    "PIDGains",
    "RobotConfig",
    "CameraMarkers",
    "CameraConfig",
    "Scenario",
]


@dataclass(frozen=True)
class Mission:
    """Interception time ``t_int`` (s) and the ball ``intercept_radius`` (m)."""

    t_int: float
    intercept_radius: float = 0.4


@dataclass(frozen=True)
class Pursuer:
    """Start position (m), initial heading (rad), velocity barrier (m/s), radius (m)."""

    start: tuple[float, float]
    v_max: float
    heading: float = 0.0
    radius: float = 0.2


@dataclass(frozen=True)
class Weights:
    """Weights of eq. (5): tracking ``w_d``, velocity barrier ``w_v``, default steering ``w_b``."""

    w_d: float
    w_v: float
    w_b: float


@dataclass(frozen=True)
class Target:
    """The target's ground-truth motion law and hull radius (m)."""

    motion: MotionLaw
    radius: float = 0.1


@dataclass(frozen=True)
class Obstacle:
    """An obstacle: unique ``name``, safety ``margin`` d_i (m, between the pursuer's centre
    and the representative circle's), steering weight ``w_b`` (already resolved from the
    default), hull radius (m).

    A shaped obstacle (``shape``, see :mod:`pursuit_ocp.scenario.shapes`) has as
    ``radius`` its representative circle's r_obs and as ``motion`` that circle
    centre's law; ``reference`` is the given law (of its body frame's origin) and
    ``clearance`` (m) the gap between the bodies asked for instead of a margin
    (None when a margin was given). Unshaped: ``shape``, ``reference`` and
    ``clearance`` are None.
    """

    name: str
    margin: float
    w_b: float
    motion: MotionLaw
    radius: float = 0.1
    shape: Optional[Shape] = None
    reference: Optional[MotionLaw] = None
    clearance: Optional[float] = None

    @property
    def body_motion(self) -> MotionLaw:
        """The law of the body frame's origin (``reference``, else ``motion``)."""
        return self.motion if self.reference is None else self.reference


@dataclass(frozen=True)
class SolverConfig:
    """Direct-transcription settings.

    Attributes
    ----------
    nodes : int
        N, the number of intervals.
    method : {'direct', 'indirect', 'both'}
    max_starts : int
        Upper bound on the initial guesses the multi-start search tries.
    safety_epsilon : float
        ε of the explicit constraints ``|p - p_obs|^2 - d^2 >= ε`` (m^2).
    tolerance : float
        The NLP solver's convergence tolerance.
    backend : {'auto', 'newton', 'ipopt', 'fatrop', 'sqp'}
        Solver of the direct method; 'auto' is the one chosen by measurement
        (Newton on the condensed problem, see :mod:`pursuit_ocp.solvers.newton`);
        every back end fails over to IPOPT
        (:func:`pursuit_ocp.planning.multistart.plan_direct`).
    margin_constraints : {'hard', 'barrier-only'}
        'hard': the margins are node bounds ``g >= eps`` as well as barriers;
        'barrier-only': the barriers alone (the paper's formulation, which can breach a
        margin when the barrier weight is low).
    max_time : float or None
        Budget of any single plan, s (None: unbounded, the default): the multi-start
        search stops launching starts when it is spent and returns the best plan so far
        (:mod:`pursuit_ocp.planning.budget`; measured on ``controller.budget_clock``).
    turn_rate : {'auto', 'off'} or float
        The turn term of the direct method (a relaxed log barrier keeping consecutive
        intervals within the robot's turn rate and ``robot.max_acceleration``):
        'auto' is on in closed loop with ``robot.max_turn_rate`` and off open loop
        (the paper's J); a number is the turn-rate limit, rad/s, on in both.
    turn_weight : float
        Weight of that term, cost units per s.
    """

    nodes: int = 50
    method: str = "direct"
    max_starts: int = 24
    safety_epsilon: float = 1e-4
    tolerance: float = 1e-8
    backend: str = "auto"
    margin_constraints: str = "hard"
    max_time: Optional[float] = None
    turn_rate: Union[str, float] = "auto"
    turn_weight: float = 0.1


@dataclass(frozen=True)
class IntentConfig:
    """How target and obstacle motion is predicted from measurements.

    See :mod:`pursuit_ocp.mission.intent`.

    Attributes
    ----------
    method : {'neville', 'least-squares', 'kalman'}
    degree : int
        Polynomial degree (polynomial methods; clamped to the samples available).
    window : int
        How many of the newest samples the polynomial methods use (> degree).
    horizon : float
        Extrapolation guard, s: beyond this look-ahead past the newest sample a
        polynomial prediction continues linearly from its state there.
    process_noise : float
        Kalman: power spectral density of the white acceleration noise, m^2/s^3.
    measurement_noise : float
        Kalman: std of a position measurement, m.
    """

    method: str = "neville"
    degree: int = 2
    window: int = 4
    horizon: float = 1.0
    process_noise: float = 0.05
    measurement_noise: float = 0.01


@dataclass(frozen=True)
class ScheduleEntry:
    """A time-triggered change of the planning settings (``controller.schedule``).

    From time ``t`` (s) on, ``v_max`` (m/s; None: unchanged) and the steering
    weights ``w_b`` (``((obstacle name, value), ...)``; names not listed are
    unchanged) replace the previous values.
    """

    t: float
    v_max: Optional[float] = None
    w_b: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class ControllerConfig:
    """Open-loop or shrinking-horizon control (contract section 1.2).

    Attributes
    ----------
    mode : {'open-loop', 'shrinking'}
    replan_period : float
        How long each plan is executed before replanning, s.
    sample_period : float
        How often the camera measures target and obstacles, s.
    intent : IntentConfig
    schedule : tuple of ScheduleEntry
        Time-triggered v_max and w_b changes, in increasing ``t``.
    adaptive_rules : bool
        Adapt v_max and w_b to each obstacle's predicted encounter (paper Sec. 5.2).
    early_replan : bool
        One extra replan as soon as the second camera frame is delivered (the
        first prediction with a velocity), instead of waiting for ``replan_period``.
    replan_max_starts : int
        Starts of the multi-start search tried when a warm-started replan fails.
    min_horizon : float
        No replanning once less than this remains to T_int; the last plan is kept, s.
    intercept_window : float
        The mission ends at the first time within this long before T_int that the
        pursuer is inside the interception ball of the true target, s.
    margin_inflation : float
        Added to every margin d_i when planning on predictions, m.
    stale_after : float
        An object without a new measurement for this long is flagged stale (one
        ``stale`` line in the mission log); it is still predicted on, s. With a
        ``region_of_interest`` a stale obstacle leaves the plan until it is seen again.
    region_of_interest : RegionOfInterest or None
        Where objects are measured (None: the whole workspace, the paper's default);
        see :mod:`pursuit_ocp.scenario.region`.
    replan_budget : float or None
        Deadline of every replan after the first plan, s (prediction, problem, solves,
        checks; build time excluded): a replan that cannot finish in time keeps the
        previous plan and is logged ``deadline``. None: no deadline.
    first_plan_budget : float or None
        Deadline of the mission's first plan, and of every replan until a plan is adopted
        (the robot holds at rest until then), s, in work units on every ``budget_clock``
        (the robot is at rest while it is made: the budget bounds the search, the same on
        every machine): its multi-start search is anytime and returns the best plan
        found in time, or none (the robot holds its position until a replan succeeds).
        The first plan is made from one measurement of each object (no velocity yet, so
        margins inflated by ``speed_prior``) and is replaced at the second frame: a search
        of seconds for it is time the world does not wait on a real link. None: only
        ``solver.max_time``.
    replan_budget_max : float or None
        The most a retry's budget grows to, s (>= ``replan_budget``): each replan in a
        row that ran out of its deadline and adopted nothing doubles the next one's
        budget, up to this; an adopted plan resets it. None: never grows.
    speed_relief : bool
        After ``k`` replans in a row that adopted no plan, the speed barrier's ``v_max``
        rises halfway to the robot's saturation speed per such replan (``v_max +
        (0.999 max_speed - v_max)(1 - 2^-k)``); an adopted plan resets it. The margins
        never change: a replan is made feasible by flying faster, never closer.
    budget_clock : {'auto', 'work', 'wall'}
        What ``replan_budget`` and ``solver.max_time`` are measured on: ``work`` units
        (:mod:`pursuit_ocp.planning.budget`, deterministic), ``wall`` time; ``auto``:
        ``work`` for a robot simulated in-process (whatever ``robot.kind`` names), ``wall``
        for one flown over a link (udp, ros).

    The closed-loop safety mechanisms (docs/closed-loop.md#safety), one switch each:

    plausible_intent : bool
        Past the intent horizon, predictions continue at a least-squares line's
        velocity capped at the measured speeds (:func:`~pursuit_ocp.mission.uncertainty.plausible`).
    risk : float or None
        Margins are inflated by the radius holding each obstacle's predicted position
        with probability ``1 - risk`` (None: no inflation).
    uncertainty_horizon : float
        The prediction uncertainty grows up to this look-ahead past the newest
        sample, and stays constant beyond, s.
    accel_floor : float
        Least model-error acceleration of the uncertainty model, m/s^2.
    speed_prior : float
        Std of an object's velocity before its second measurement, m/s.
    tracking_allowance : float
        Added to the plans' margins (not the safety layer's): room for tracking error, m.
    safety_filter : bool
        The safety layer checks every tracked command against the latest predictions.
    safety_lookahead : float
        How far ahead the safety layer checks a command and its backup, s.
    recovery : bool
        A replan that starts inside a margin may not come closer (its margin starts at
        the current clearance); a target end inside a margin moves the plan's end to
        the nearest safe point, and so does one out of reach. False: the nominal
        margins (a replan that starts inside one then fails: there is no repair).
    terminal_replans : bool
        Replan on every new target frame once the schedule has no replan left before
        ``min_horizon``; the schedule restarts at the early replan (a frame delivery).
    intent_selection : bool
        Each object is predicted by whichever of the configured predictor, a
        least-squares line and a least-squares parabola has erred least on its own
        recent samples (:func:`~pursuit_ocp.mission.foresight.candidates`).
    calibrate_spread : bool
        Each object's uncertainty is scaled up (never down) until its chance radius
        holds its own recent innovations at the chance level (split-conformal).
    commitment : float or None
        Hysteresis between homotopy classes (:mod:`~pursuit_ocp.mission.commitment`): a
        replan's plan that passes an obstacle the plan in force came near on the other
        side is adopted only when it is cheaper than the best plan of the class in force
        by more than this fraction of that plan's cost (floored at 1), among the optima
        of the replan's attempt. None or 0: no commitment (the plan as before).
    """

    mode: str = "open-loop"
    replan_period: float = 0.8
    sample_period: float = 0.4
    intent: IntentConfig = field(default_factory=IntentConfig)
    schedule: tuple[ScheduleEntry, ...] = ()
    adaptive_rules: bool = False
    early_replan: bool = True
    replan_max_starts: int = 8
    min_horizon: float = 0.5
    intercept_window: float = 0.5
    margin_inflation: float = 0.0
    stale_after: float = 1.2
    region_of_interest: Optional[RegionOfInterest] = None
    replan_budget: Optional[float] = 0.010
    replan_budget_max: Optional[float] = 0.04
    first_plan_budget: Optional[float] = 0.125
    speed_relief: bool = True
    budget_clock: str = "auto"
    plausible_intent: bool = True
    risk: Optional[float] = 0.05
    uncertainty_horizon: float = 1.6
    accel_floor: float = 0.05
    speed_prior: float = 0.5
    tracking_allowance: float = 0.03
    safety_filter: bool = True
    safety_lookahead: float = 1.0
    recovery: bool = True
    terminal_replans: bool = True
    intent_selection: bool = True
    calibrate_spread: bool = True
    commitment: Optional[float] = 0.1


@dataclass(frozen=True)
class PIDGains:
    """Gains of the low-level reference tracker (:class:`pursuit_ocp.mission.robot.PIDTracker`).

    Speed: ``v = v_ref cos(e_theta) + kp_v e_x + ki_v int e_x + kd_v de_x/dt`` with
    ``e_x`` the along-track error (m). Turn rate: a PID on the heading error
    towards ``theta_ref + atan(k_lateral e_y)`` (``e_y`` the cross-track error, m).
    """

    kp_v: float = 1.5
    ki_v: float = 0.2
    kd_v: float = 0.05
    kp_w: float = 6.0
    ki_w: float = 0.0
    kd_w: float = 0.1
    k_lateral: float = 3.0


@dataclass(frozen=True)
class RobotConfig:
    """The robot that executes the plan in closed loop (see :mod:`pursuit_ocp.mission.robot`).

    Attributes
    ----------
    kind : {'unicycle', 'udp', 'ros'}
    seed : int
        Seed of every random draw (sensor noise).
    camera_std : float
        Std of each camera position measurement, m.
    camera_latency : float
        Delay from capture to delivery of a camera frame, s.
    odometry_speed_std, odometry_turn_std : float
        Std of the white noise on the measured speed (m/s) and turn rate (rad/s)
        that odometry integrates into the pose estimate.
    max_speed : float
        Saturation speed, m/s.
    max_turn_rate : float
        Saturation turn rate, rad/s.
    max_acceleration : float
        Limit on the rate of change of the speed, m/s^2.
    pid : PIDGains
    sim_step : float
        Simulation and control step, s.
    watchdog_timeout : float
        UDP robot: ramp to a stop when no valid plan arrived for this long, s.
    stop_deceleration : float
        UDP robot: deceleration of that controlled stop (the brakes), m/s^2.
    link_timeout : float
        UDP client: re-handshake after this long without valid feedback, s.
    resend_period : float
        UDP client: the current plan is resent this often, s.
    plan_window : float
        UDP client: how far ahead each PLAN datagram reaches, s.
    """

    kind: str = "unicycle"
    seed: int = 0
    camera_std: float = 0.01
    camera_latency: float = 0.1
    odometry_speed_std: float = 0.02
    odometry_turn_std: float = 0.02
    max_speed: float = 1.8
    max_turn_rate: float = 5.235987755982989  # 300 deg/s
    max_acceleration: float = 3.0
    pid: PIDGains = field(default_factory=PIDGains)
    sim_step: float = 0.02
    watchdog_timeout: float = 1.0
    stop_deceleration: float = 5.0
    link_timeout: float = 1.2
    resend_period: float = 0.1
    plan_window: float = 2.0


@dataclass(frozen=True)
class Scenario:
    """A whole validated scenario. ``source`` is the file it came from, if any."""

    name: str
    mission: Mission
    pursuer: Pursuer
    weights: Weights
    target: Target
    obstacles: tuple[Obstacle, ...] = ()
    solver: SolverConfig = field(default_factory=SolverConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: Optional[CameraConfig] = None
    description: str = ""
    source: Optional[Path] = None

    @property
    def closed_loop(self) -> bool:
        """True when the controller replans from measurements."""
        return self.controller.mode != "open-loop"
