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
from .controller_config import ControllerConfig, IntentConfig, ScheduleEntry
from .motion import MotionLaw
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
