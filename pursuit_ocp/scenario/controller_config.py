"""Frozen configuration records of the closed loop (``controller``, its ``intent`` and
``schedule``; see docs/closed-loop.md).

Plain data, built and validated by :mod:`pursuit_ocp.scenario.loader`;
:mod:`pursuit_ocp.scenario.config` re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from .region import RegionOfInterest

__all__ = ["IntentConfig", "ScheduleEntry", "ControllerConfig"]


@dataclass(frozen=True)
class IntentConfig:
    """How target and obstacle motion is predicted from measurements.

    See :mod:`pursuit_ocp.mission.intent`.

    Attributes
    ----------
    method : {'neville', 'least-squares', 'kalman', 'arc'}
        The predictor (:data:`pursuit_ocp.mission.intent.PREDICTORS`); ``arc`` is a
        coordinated turn (constant speed and turn rate) and reads only ``window``.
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
        One extra replan as soon as the first camera frame after the first plan's is
        delivered (without ``lead_in_frames`` the first prediction with a velocity), instead
        of waiting for ``replan_period``: the schedule then meets the frame deliveries.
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
        Deadline of the mission's first plan (t = 0, before the robot moves), s, in work
        units on every ``budget_clock`` (the robot is at rest while it is made: the budget
        bounds the search, the same on every machine): its multi-start search is anytime
        and returns the best plan found in time, or none (the robot holds its position
        until a replan succeeds; those replans have ``replan_budget_max``).
        Without ``lead_in_frames`` the first plan is made from one measurement of each
        object (no velocity yet, so margins inflated by ``speed_prior``); it is replaced at
        the next frame either way: a search of seconds for it is time the world does not
        wait on a real link. None: only ``solver.max_time``.
    replan_budget_max : float or None
        The most a retry's budget grows to, s (>= ``replan_budget``): each replan in a
        row that ran out of its deadline and adopted nothing doubles the next one's
        budget, up to this; an adopted plan resets it. A replan after the first plan
        while no plan has been adopted yet has this budget at once. None: never grows.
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

    lead_in_frames : int
        Frames the simulated camera captured before t = 0 (at ``-k sample_period, ...``,
        each object at its initial velocity then), delivered with the first frame: the
        first plan knows every object's velocity instead of starting blind (0: the first
        plan sees one frame, :class:`~pursuit_ocp.mission.camera.SimulatedCamera`).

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
    halt_hypothesis : bool
        The safety layer also keeps clear of where each obstacle would stand had it
        stopped since its newest measurement (:mod:`~pursuit_ocp.mission.safety`): a
        halt shows only in the next camera frame.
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
        least-squares line, a least-squares parabola and a coordinated turn has erred
        least on its own recent samples (:func:`~pursuit_ocp.mission.foresight.candidates`).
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
    lead_in_frames: int = 3
    plausible_intent: bool = True
    risk: Optional[float] = 0.05
    uncertainty_horizon: float = 1.6
    accel_floor: float = 0.05
    speed_prior: float = 0.5
    tracking_allowance: float = 0.03
    safety_filter: bool = True
    safety_lookahead: float = 1.0
    halt_hypothesis: bool = True
    recovery: bool = True
    terminal_replans: bool = True
    intent_selection: bool = True
    calibrate_spread: bool = True
    commitment: Optional[float] = 0.1
