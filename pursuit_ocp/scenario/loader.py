"""Read and validate scenario files (contract section 1).

The only module that reads scenario files. :func:`load_scenario` parses YAML
(:func:`.yaml_io.read_yaml`); :func:`scenario_from_dict` is the single
validation path (also for scenarios built in code) and ends with
:func:`check_feasible`. Every problem is a :class:`ScenarioError` naming the
file, the key path and what was expected. Sections are validated from small
tables (``_MISSION``, ``_SOLVER``, ... up to :data:`SCENARIO_KEYS`) of the
checkers of :mod:`.checks`, motion laws from :data:`.laws.LAWS`: adding a key
is one line there, plus the field of the config dataclass, and the JSON
Schema (:mod:`.schema`) follows by itself.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any, NoReturn, Optional, Union

import numpy as np
import numpy.typing as npt

from ..errors import ScenarioError
from .checks import (
    ANY_TEXT,
    BOOL,
    NONNEG,
    POSITIVE,
    RADIANS,
    RADIANS_NONNEG,
    RADIANS_POSITIVE,
    VEC2,
    Invalid,
    Key,
    Registered,
    checker,
    described,
    fields,
    integer,
    fields_schema,
    is_list,
    join,
    mapping,
    nullable,
    section,
    text,
)
from .config import (
    ControllerConfig,
    IntentConfig,
    Mission,
    PIDGains,
    Pursuer,
    RobotConfig,
    ScheduleEntry,
    Scenario,
    SolverConfig,
    Target,
    Weights,
)
from .camera import CAMERA, check_camera_names
from .obstacles import OBSTACLE_SCHEMA_RULES, SHAPE, obstacle_from_fields
from .region import REGION
from .laws import MOTION
from .motion import MotionLaw
from .examples import resolve_example
from .yaml_io import read_yaml

__all__ = ["load_scenario", "scenario_from_dict", "check_feasible", "SCENARIO_KEYS"]

PathLike = Union[str, Path]


def load_scenario(path: PathLike) -> Scenario:
    """Read, validate and check a scenario file.

    Parameters
    ----------
    path : str or Path
        A YAML file following contract section 1, or ``example:NAME`` for a
        shipped example (:func:`~pursuit_ocp.scenario.examples.example_names`).

    Returns
    -------
    Scenario
        With ``source = Path(path)`` (the example's file for ``example:NAME``).

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, empty or not YAML, or its
        content is invalid or infeasible (see :func:`scenario_from_dict`),
        or ``example:NAME`` names no shipped example.
    """
    path = resolve_example(path, "scenarios")
    return scenario_from_dict(
        read_yaml(path, "a YAML scenario file", "a mapping of scenario keys"), source=path
    )


# ---------------------------------------------------------- section tables


def _check_intent(intent: IntentConfig, path: str) -> None:
    if intent.method in ("neville", "least-squares") and intent.window <= intent.degree:
        raise Invalid(
            join(path, "window"),
            f"expected window > degree ({intent.degree}) for {intent.method}, got {intent.window}",
        )


def _check_controller(ctl: ControllerConfig, path: str) -> None:
    grown, budget = ctl.replan_budget_max, ctl.replan_budget
    if grown is not None and budget is not None and grown < budget:
        raise Invalid(
            join(path, "replan_budget_max"),
            f"expected null or a number >= replan_budget ({budget:g}), got {grown:g}",
        )


@described(
    "a mapping {obstacle name: steering weight >= 0}",
    lambda: {"type": "object", "additionalProperties": NONNEG.schema()},
)
def _weight_map(value: Any, path: str) -> tuple[tuple[str, float], ...]:
    """``{obstacle name: w_b}`` as a tuple of pairs (names are checked later)."""
    mapping(value, path, _weight_map.expected)
    return tuple((str(k), NONNEG(v, join(path, k))) for k, v in value.items())


@described(
    "a list of {t, v_max, w_b} mappings",
    lambda: {"type": "array", "items": fields_schema(_SCHEDULE_ENTRY)},
)
def _schedule(value: Any, path: str) -> tuple[ScheduleEntry, ...]:
    """``controller.schedule``: entries with strictly increasing ``t``."""
    checker(_schedule.expected, is_list)(value, path)
    entries = [
        ScheduleEntry(**fields(item, f"{path}[{i}]", _SCHEDULE_ENTRY))
        for i, item in enumerate(value)
    ]
    for i in range(1, len(entries)):
        if entries[i].t <= entries[i - 1].t:
            raise Invalid(
                f"{path}[{i}].t",
                f"expected t strictly increasing, got {entries[i].t:g} after {entries[i - 1].t:g}",
            )
    return tuple(entries)


@described(
    "a list of obstacle mappings (may be empty)",
    lambda: {"type": "array", "items": {**fields_schema(_OBSTACLE), **OBSTACLE_SCHEMA_RULES}},
)
def _obstacle_list(value: Any, path: str) -> list[dict[str, Any]]:
    """Obstacle field kwargs (``w_b`` is resolved later); names must be unique."""
    checker(_obstacle_list.expected, is_list)(value, path)
    items: list[dict[str, Any]] = []
    first: dict[Any, int] = {}
    for i, item in enumerate(value):
        obstacle = fields(item, f"{path}[{i}]", _OBSTACLE)
        name = obstacle["name"]
        if name in first:
            raise Invalid(
                f"{path}[{i}].name",
                f"duplicate obstacle name {name!r} (also {path}[{first[name]}].name)",
            )
        first[name] = i
        items.append(obstacle)
    return items


_MISSION = {"t_int": Key(POSITIVE, True), "intercept_radius": Key(POSITIVE)}
_PURSUER = {
    "start": Key(VEC2, True),
    "heading_deg": Key(RADIANS, attr="heading"),
    "v_max": Key(POSITIVE, True),
    "radius": Key(NONNEG),
}
_WEIGHTS = {"w_d": Key(NONNEG, True), "w_v": Key(POSITIVE, True), "w_b": Key(NONNEG, True)}
_TARGET = {"radius": Key(NONNEG), "motion": Key(MOTION, True)}
_OBSTACLE: dict[str, Key] = {
    "name": Key(text(r"\S.*", "a non-empty string"), True),
    "radius": Key(NONNEG),
    "margin": Key(POSITIVE),
    "w_b": Key(NONNEG),
    "motion": Key(MOTION, True),
    "shape": Key(SHAPE),
    "clearance": Key(NONNEG),
}
_SOLVER = {
    "nodes": Key(integer(4)),
    "method": Key(Registered("solver.method")),
    "max_starts": Key(integer(1)),
    "safety_epsilon": Key(POSITIVE),
    "tolerance": Key(POSITIVE),
    "backend": Key(Registered("solver.backend")),
    "margin_constraints": Key(Registered("solver.margin_constraints")),
    "max_time": Key(nullable(POSITIVE, "unbounded")),
    "turn_rate": Key(Registered("solver.turn_rate", POSITIVE)),
    "turn_weight": Key(NONNEG),
}
_INTENT = {
    "method": Key(Registered("controller.intent.method")),
    "degree": Key(integer(0)),
    "window": Key(integer(1)),
    "horizon": Key(POSITIVE),
    "process_noise": Key(NONNEG),
    "measurement_noise": Key(POSITIVE),
}
_SCHEDULE_ENTRY: dict[str, Key] = {
    "t": Key(NONNEG, True),
    "v_max": Key(POSITIVE),
    "w_b": Key(_weight_map),
}
#: ``controller.risk``: a probability strictly between 0 and 1, or null (no inflation).
RISK = checker(
    "a number strictly between 0 and 1, or null",
    lambda v: v is None or (isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1),
    lambda v: None if v is None else float(v),
    schema={
        "oneOf": [
            {"type": "null"},
            {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1},
        ]
    },
)
#: ``controller.commitment``: a fraction in [0, 1), or null (no commitment, as 0).
COMMITMENT = checker(
    "a number in [0, 1), or null",
    lambda v: v is None or (isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < 1),
    lambda v: None if v is None else float(v),
    schema={"oneOf": [{"type": "null"}, {"type": "number", "minimum": 0, "exclusiveMaximum": 1}]},
)
_CONTROLLER = {
    "mode": Key(Registered("controller.mode")),
    "replan_period": Key(POSITIVE),
    "sample_period": Key(POSITIVE),
    "intent": Key(section(IntentConfig, _INTENT, _check_intent)),
    "schedule": Key(_schedule),
    "adaptive_rules": Key(BOOL),
    "early_replan": Key(BOOL),
    "replan_max_starts": Key(integer(1)),
    "min_horizon": Key(POSITIVE),
    "intercept_window": Key(NONNEG),
    "margin_inflation": Key(NONNEG),
    "stale_after": Key(POSITIVE),
    "region_of_interest": Key(REGION),
    "replan_budget": Key(nullable(POSITIVE, "no deadline")),
    "replan_budget_max": Key(nullable(POSITIVE, "the budget never grows")),
    "first_plan_budget": Key(nullable(POSITIVE, "no deadline")),
    "speed_relief": Key(BOOL),
    "budget_clock": Key(Registered("controller.budget_clock")),
    "plausible_intent": Key(BOOL),
    "risk": Key(RISK),
    "uncertainty_horizon": Key(POSITIVE),
    "accel_floor": Key(NONNEG),
    "speed_prior": Key(NONNEG),
    "tracking_allowance": Key(NONNEG),
    "safety_filter": Key(BOOL),
    "safety_lookahead": Key(POSITIVE),
    "recovery": Key(BOOL),
    "terminal_replans": Key(BOOL),
    "intent_selection": Key(BOOL),
    "calibrate_spread": Key(BOOL),
    "commitment": Key(COMMITMENT),
}
_PID = {
    "kp_v": Key(NONNEG),
    "ki_v": Key(NONNEG),
    "kd_v": Key(NONNEG),
    "kp_w": Key(NONNEG),
    "ki_w": Key(NONNEG),
    "kd_w": Key(NONNEG),
    "k_lateral": Key(NONNEG),
}
_ROBOT = {
    "kind": Key(Registered("robot.kind")),
    "seed": Key(integer(0)),
    "camera_std": Key(NONNEG),
    "camera_latency": Key(NONNEG),
    "odometry_speed_std": Key(NONNEG),
    "odometry_turn_std_deg": Key(RADIANS_NONNEG, attr="odometry_turn_std"),
    "max_speed": Key(POSITIVE),
    "max_turn_rate_deg": Key(RADIANS_POSITIVE, attr="max_turn_rate"),
    "max_acceleration": Key(POSITIVE),
    "pid": Key(section(PIDGains, _PID)),
    "sim_step": Key(POSITIVE),
    "watchdog_timeout": Key(POSITIVE),
    "stop_deceleration": Key(POSITIVE),
    "link_timeout": Key(POSITIVE),
    "resend_period": Key(POSITIVE),
    "plan_window": Key(POSITIVE),
}
#: The top-level keys of a scenario file: ``{key: Key(checker, required, attr)}``.
SCENARIO_KEYS = {
    "name": Key(text(r"[a-z0-9_-]+", "a name matching [a-z0-9_-]+"), True),
    "description": Key(ANY_TEXT),
    "mission": Key(section(Mission, _MISSION), True),
    "pursuer": Key(section(Pursuer, _PURSUER), True),
    "weights": Key(section(Weights, _WEIGHTS), True),
    "target": Key(section(Target, _TARGET), True),
    "obstacles": Key(_obstacle_list),
    "solver": Key(section(SolverConfig, _SOLVER)),
    "controller": Key(section(ControllerConfig, _CONTROLLER, _check_controller)),
    "robot": Key(section(RobotConfig, _ROBOT)),
    "camera": Key(CAMERA),
}


# ---------------------------------------------------------- whole scenario


def scenario_from_dict(data: Any, source: Optional[PathLike] = None) -> Scenario:
    """Validate a scenario given as plain data (e.g. parsed YAML).

    Parameters
    ----------
    data : Mapping
        Keys as in contract section 1 (and 1.2 for closed loop).
    source : str or Path, optional
        The file ``data`` came from, for messages (``'<scenario>'`` if None).

    Returns
    -------
    Scenario
        Angles in radians, each obstacle's ``w_b`` resolved (``weights.w_b``
        unless given), a shaped obstacle's circle, margin and centre law
        resolved (:func:`.obstacles.obstacle_from_fields`), checked by
        :func:`check_feasible`.

    Raises
    ------
    ScenarioError
        On an unknown or missing key, a wrong type or value, or an
        infeasible scenario.
    """
    try:
        values = fields(data, "", SCENARIO_KEYS)
        w_b, r_pursuer = values["weights"].w_b, values["pursuer"].radius
        values["obstacles"] = tuple(
            obstacle_from_fields(obstacle, f"obstacles[{i}]", w_b, r_pursuer)
            for i, obstacle in enumerate(values.get("obstacles", ()))
        )
    except Invalid as exc:
        raise ScenarioError(source, exc.path, exc.reason) from None
    scenario = Scenario(**values, source=None if source in (None, "") else Path(source))
    _check_closed_loop(scenario)
    check_feasible(scenario)
    return scenario


def _check_closed_loop(scenario: Scenario) -> None:
    """Cross-section checks of ``controller``, ``robot`` and ``camera``: schedule names and
    times, steps, marked obstacle names."""
    ctl, names = scenario.controller, [o.name for o in scenario.obstacles]

    def fail(path: str, reason: str) -> NoReturn:
        raise ScenarioError(scenario.source, path, reason)

    for i, entry in enumerate(ctl.schedule):
        if entry.t >= scenario.mission.t_int:
            fail(
                f"controller.schedule[{i}].t",
                f"expected t < mission.t_int ({scenario.mission.t_int:g}), got {entry.t:g}",
            )
        for name, _ in entry.w_b:
            if name not in names:
                hint = difflib.get_close_matches(name, names, n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                fail(
                    join(f"controller.schedule[{i}].w_b", name),
                    f"unknown obstacle name{tip} (obstacles: {', '.join(names) or 'none'})",
                )
    bad = check_camera_names(scenario.camera, names)
    if bad is not None:
        fail(*bad)
    step = scenario.robot.sim_step
    for key in ("replan_period", "sample_period"):
        if step > getattr(ctl, key):
            fail(
                "robot.sim_step",
                f"expected sim_step <= controller.{key} ({getattr(ctl, key):g}), got {step:g}",
            )


def check_feasible(scenario: Scenario) -> None:
    """Reject a scenario that cannot have a solution, before any solve.

    Parameters
    ----------
    scenario : Scenario

    Raises
    ------
    ScenarioError
        At ``pursuer.start`` if the start is within (centre distance <=
        margin) an obstacle's margin at t = 0; at ``obstacles[i].margin`` if
        the target at T_int is within obstacle i's margin at T_int; at
        ``target.motion`` if the target at T_int is ``v_max * T_int`` or
        farther from the start.
    """
    t_int, v_max = scenario.mission.t_int, scenario.pursuer.v_max
    start = scenario.pursuer.start

    def fail(path: str, reason: str) -> NoReturn:
        raise ScenarioError(scenario.source, path, reason)

    def where(law: MotionLaw, t: float, path: str) -> npt.NDArray[np.float64]:
        with np.errstate(all="ignore"):
            p = np.asarray(law.position(t), dtype=float)
        if not np.all(np.isfinite(p)):
            fail(path, f"the position at t = {t:g} s is not a finite number (overflow)")
        return p

    goal = where(scenario.target.motion, t_int, "target.motion")
    for i, obs in enumerate(scenario.obstacles):
        at = f"obstacles[{i}].motion"
        d0 = math.hypot(*(where(obs.motion, 0.0, at) - start))
        if d0 <= obs.margin:
            fail(
                "pursuer.start",
                f"the start is inside the margin of obstacle {obs.name!r} "
                f"(obstacles[{i}]) at t = 0: centre distance {d0:.3g} m "
                f"<= margin {obs.margin:g} m",
            )
        d1 = math.hypot(*(where(obs.motion, t_int, at) - goal))
        if d1 <= obs.margin:
            fail(
                f"obstacles[{i}].margin",
                f"the target at T_int = {t_int:g} s is inside the "
                f"margin of obstacle {obs.name!r}: centre distance "
                f"{d1:.3g} m <= margin {obs.margin:g} m",
            )
    dist = math.hypot(*(goal - start))
    if dist >= v_max * t_int:
        fail(
            "target.motion",
            f"target out of reach: needs {dist / t_int:.3g} m/s average "
            f"({dist:.3g} m in {t_int:g} s), v_max is {v_max:g} m/s",
        )
