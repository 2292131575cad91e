"""The keys of a scenario file: one table per section (``{key: Key(checker, required,
attr)}``), every allowed value listed once, and the checks a section makes across its keys.

:mod:`pursuit_ocp.scenario.loader` validates a scenario against :data:`SCENARIO_KEYS`.
"""

from __future__ import annotations

from typing import Any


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
    SolverConfig,
    Target,
    Weights,
)
from .camera import CAMERA
from .obstacles import OBSTACLE_SCHEMA_RULES, SHAPE
from .region import REGION
from .laws import MOTION

__all__ = ["SCENARIO_KEYS"]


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
    "lead_in_frames": Key(integer(0)),
    "plausible_intent": Key(BOOL),
    "risk": Key(RISK),
    "uncertainty_horizon": Key(POSITIVE),
    "accel_floor": Key(NONNEG),
    "speed_prior": Key(NONNEG),
    "tracking_allowance": Key(NONNEG),
    "safety_filter": Key(BOOL),
    "safety_lookahead": Key(POSITIVE),
    "halt_hypothesis": Key(BOOL),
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
