"""Read and validate scenario files (contract section 1).

The only module that reads scenario files. :func:`load_scenario` parses YAML;
:func:`scenario_from_dict` is the single validation path (also for scenarios
built in code) and ends with :func:`check_feasible`. Every problem is a
:class:`ScenarioError` naming the file, the key path and what was expected.
Sections are validated from small tables (``_MISSION``, ``_SOLVER``, ...):
adding a key is one line there, plus the field of the config dataclass.
"""
from __future__ import annotations

import difflib
import math
import numbers
import re
import reprlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Callable, NamedTuple, Optional, Union

import numpy as np
import yaml

from ..errors import ScenarioError
from . import registry
from .config import (ControllerConfig, IntentConfig, Mission, Obstacle, PIDGains, Pursuer,
                     RobotConfig, ScheduleEntry, Scenario, SolverConfig, Target, Weights)
from .motion import Arc, Linear, MotionLaw, Phase, Phases, Static, Waypoints

__all__ = ["load_scenario", "scenario_from_dict", "check_feasible", "read_yaml",
           "show_value"]

PathLike = Union[str, Path]


class _Invalid(Exception):
    """Raised while validating; becomes a ScenarioError once the source is known."""

    def __init__(self, path: str, reason: str):
        super().__init__(path, reason)
        self.path, self.reason = path, reason


# ---------------------------------------------------------------- YAML input

class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that rejects duplicate mapping keys (with their key path)."""

    def construct_document(self, node):
        _check_duplicates(node, "", set())
        return super().construct_document(node)


def _check_duplicates(node, path: str, seen: set) -> None:
    if id(node) in seen:                    # aliases share (or loop back to) nodes
        return
    seen.add(id(node))
    if isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_duplicates(item, f"{path}[{i}]", seen)
    elif isinstance(node, yaml.MappingNode):
        first: dict = {}
        for key, value in node.value:
            scalar = isinstance(key, yaml.ScalarNode)
            sub = _join(path, key.value) if scalar else path
            if scalar and key.tag != "tag:yaml.org,2002:merge":
                line = key.start_mark.line + 1
                if (key.tag, key.value) in first:
                    raise _Invalid(sub, f"duplicate key {key.value!r} (line {line}; "
                                        f"first at line {first[key.tag, key.value]})")
                first[key.tag, key.value] = line
            _check_duplicates(value, sub, seen)


def load_scenario(path: PathLike) -> Scenario:
    """Read, validate and check a scenario file.

    Parameters
    ----------
    path : str or Path
        A YAML file following contract section 1.

    Returns
    -------
    Scenario
        With ``source = Path(path)``.

    Raises
    ------
    ScenarioError
        If the file is missing, unreadable, empty or not YAML, or its
        content is invalid or infeasible (see :func:`scenario_from_dict`).
    """
    return scenario_from_dict(read_yaml(path, "a YAML scenario file", "a mapping of scenario keys"),
                              source=path)


def read_yaml(path: PathLike, what: str, content: Optional[str] = None,
              error: type = ScenarioError) -> Any:
    """The YAML document of a file, every reading problem a one-line ``error``.

    Duplicate mapping keys are an error (naming their key path and lines),
    as are files that are missing, not UTF-8, not YAML (with the position)
    or empty.

    Parameters
    ----------
    path : str or Path
    what : str
        What the file should be, for messages (``'a YAML sweep file'``).
    content : str, optional
        What an empty file should have held (default: ``what``).
    error : type
        :class:`ScenarioError` or a subclass, raised as ``error(path, key_path, reason)``.

    Returns
    -------
    Any
        The parsed document (not None).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(path, "", f"not UTF-8 text (byte {exc.start}); expected {what}") from None
    except OSError as exc:
        reason = {FileNotFoundError: "no such file",
                  IsADirectoryError: f"is a directory, expected {what}"}
        raise error(path, "", reason.get(type(exc), f"cannot read the file: "
                                                     f"{exc.strerror or exc}")) from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)   # noqa: S506 (a SafeLoader)
    except _Invalid as exc:             # a duplicate key
        raise error(path, exc.path, exc.reason) from None
    except yaml.YAMLError as exc:
        raise error(path, "", _yaml_problem(exc)) from None
    if data is None:
        raise error(path, "", f"the file is empty; expected {content or what}")
    return data


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """'not valid YAML at line L, column C: problem (context at line K)'."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    if mark is None:
        return f"not valid YAML: {exc}"
    text = f"not valid YAML at line {mark.line + 1}, column {mark.column + 1}: " \
           f"{getattr(exc, 'problem', None) or exc}"
    context, cmark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
    if context and cmark is not None and cmark is not mark:
        text += f" ({context} at line {cmark.line + 1})"
    return text


# ------------------------------------------------------------ value checkers
# A checker is ``check(value, path) -> converted value`` with an ``expected`` text.

def _join(path: str, key: Any) -> str:
    key = str(key) if re.fullmatch(r"[\w-]+", str(key)) else repr(key)   # odd keys quoted
    return f"{path}.{key}" if path else key


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 2, 4, 4, 3
_REPR.maxstring, _REPR.maxother = 40, 40


def show_value(value: Any) -> str:
    """A short one-line rendering of a found value, for error messages."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return {None: "null", True: "true (a boolean)", False: "false (a boolean)"}[value]
    text = _REPR.repr(value)                # bounded, even for alias-bombed structures
    text = text if len(text) <= 80 else text[:77] + "..."
    if isinstance(value, str) and re.fullmatch(r"\s*[-+]?\d+[eE][-+]?\d+\s*", value):
        text += " (text: YAML reads 1e3 as a string, write 1.0e3)"
    return text


def _finite(value) -> bool:
    """A finite real number, not a bool (ints are accepted)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:                   # an int too large for a float
        return False


def _is_list(value) -> bool:
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1)


def _checker(expected: str, ok: Callable[[Any], Any], convert: Callable = lambda v: v,
             options: tuple = ()):
    """A checker accepting ``value`` when ``ok(value)``; ``options`` feed 'did you mean'."""
    def check(value, path):
        if ok(value):
            return convert(value)
        hint = difflib.get_close_matches(str(value), options, n=1) if options else []
        tip = f"; did you mean {hint[0]!r}?" if hint else ""
        raise _Invalid(path, f"expected {expected}, got {show_value(value)}{tip}")
    check.expected = expected
    return check


def _real(op: str, bound: float):
    test = {">": lambda v: v > bound, ">=": lambda v: v >= bound}[op]
    return _checker(f"a finite number {op} {bound:g}", lambda v: _finite(v) and test(v), float)


def _integer(lo: int):
    return _checker(f"an integer >= {lo}", lambda v: isinstance(v, numbers.Integral)
                    and not isinstance(v, (bool, np.bool_)) and v >= lo, int)


def _choice(*options: str):
    return _checker("one of " + ", ".join(map(repr, options)),
                    lambda v: isinstance(v, str) and v in options, options=options)


class _Registered:
    """Checker of a key whose values the implementing layer registers (:mod:`.registry`);
    the list is read at validation time, so it is complete once the package is imported."""

    def __init__(self, key_path: str):
        self.key_path = key_path

    @property
    def expected(self) -> str:
        return "one of " + ", ".join(map(repr, registry.choices(self.key_path)))

    def __call__(self, value, path):
        return _choice(*registry.choices(self.key_path))(value, path)


def _text(pattern: str, expected: str):
    return _checker(expected, lambda v: isinstance(v, str) and re.fullmatch(pattern, v))


def _floats(n: int, expected: str, alone: bool = False):
    """n finite numbers as a tuple; with ``alone``, a single number is accepted too."""
    return _checker(expected, lambda v: (alone and _finite(v)) or (
        _is_list(v) and len(v) == n and all(map(_finite, v))),
        lambda v: float(v) if _finite(v) else tuple(float(x) for x in v))


def _nonempty_list(items: str):
    return _checker(f"a non-empty list of {items}", lambda v: _is_list(v) and len(v) > 0)


_POSITIVE, _NONNEG = _real(">", 0.0), _real(">=", 0.0)
_BOOL = _checker("true or false", lambda v: isinstance(v, (bool, np.bool_)), bool)
_RADIANS = _checker("a finite angle in degrees", _finite, lambda v: math.radians(float(v)))
_RADIANS_POSITIVE = _checker("a finite number of degrees > 0", lambda v: _finite(v) and v > 0,
                             lambda v: math.radians(float(v)))
_RADIANS_NONNEG = _checker("a finite number of degrees >= 0", lambda v: _finite(v) and v >= 0,
                           lambda v: math.radians(float(v)))
_VEC2 = _floats(2, "[x, y], a list of 2 finite numbers")
_POINT = _floats(3, "[t, x, y], a list of 3 finite numbers")
_ACCELERATION = _floats(2, "[ax, ay], or a finite number along the initial direction of "
                           "motion", alone=True)


def _mapping(value, path: str, expected: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise _Invalid(path, f"expected {expected}, got {show_value(value)}")
    return value


def _known(data: Mapping, path: str, allowed) -> None:
    """Reject keys not in ``allowed``, suggesting the closest allowed one."""
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            hint = difflib.get_close_matches(str(key), allowed, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise _Invalid(_join(path, key),
                           f"unknown key{tip} (allowed: {', '.join(allowed)})")


def _require(data: Mapping, path: str, key: str, check):
    if key not in data:
        raise _Invalid(_join(path, key), f"missing required key, expected {check.expected}")
    return check(data[key], _join(path, key))


# ---------------------------------------------------------- section tables

class _Key(NamedTuple):
    """One key of a section: its checker, whether required, the field it fills."""

    check: Callable
    required: bool = False
    attr: Optional[str] = None


def _fields(data, path: str, spec: dict) -> dict:
    """Validate a mapping against ``spec``; return the keys given, as field kwargs."""
    _mapping(data, path, f"a mapping with keys {', '.join(spec)}")
    _known(data, path, spec)
    return {k.attr or key: _require(data, path, key, k.check)
            for key, k in spec.items() if k.required or key in data}


def _section(cls, spec: dict, post: Optional[Callable] = None):
    """Checker building ``cls`` from a mapping validated against ``spec``."""
    def check(value, path):
        obj = cls(**_fields(value, path, spec))
        if post is not None:
            post(obj, path)
        return obj
    check.expected = f"a mapping with keys {', '.join(spec)}"
    return check


def _check_intent(intent: IntentConfig, path: str) -> None:
    if intent.method in ("neville", "least-squares") and intent.window <= intent.degree:
        raise _Invalid(_join(path, "window"), f"expected window > degree ({intent.degree}) "
                                              f"for {intent.method}, got {intent.window}")


def _weight_map(value, path):
    """``{obstacle name: w_b}`` as a tuple of pairs (names are checked later)."""
    _mapping(value, path, _weight_map.expected)
    return tuple((str(k), _NONNEG(v, _join(path, k))) for k, v in value.items())


_weight_map.expected = "a mapping {obstacle name: steering weight >= 0}"


def _schedule(value, path):
    """``controller.schedule``: entries with strictly increasing ``t``."""
    _checker(_schedule.expected, _is_list)(value, path)
    entries = [ScheduleEntry(**_fields(item, f"{path}[{i}]", _SCHEDULE_ENTRY))
               for i, item in enumerate(value)]
    for i in range(1, len(entries)):
        if entries[i].t <= entries[i - 1].t:
            raise _Invalid(f"{path}[{i}].t", f"expected t strictly increasing, got "
                                             f"{entries[i].t:g} after {entries[i - 1].t:g}")
    return tuple(entries)


_schedule.expected = "a list of {t, v_max, w_b} mappings"


def _motion_check(segment: bool):
    def check(value, path):
        return _motion_law(value, path, segment)
    check.expected = ("a motion law without start/position" if segment else "a motion law") \
        + ": a mapping with a 'type' key"
    return check


def _obstacle_list(value, path):
    """Obstacle field kwargs (``w_b`` is resolved later); names must be unique."""
    _checker(_obstacle_list.expected, _is_list)(value, path)
    items, first = [], {}
    for i, item in enumerate(value):
        fields = _fields(item, f"{path}[{i}]", _OBSTACLE)
        name = fields["name"]
        if name in first:
            raise _Invalid(f"{path}[{i}].name", f"duplicate obstacle name {name!r} "
                                                f"(also {path}[{first[name]}].name)")
        first[name] = i
        items.append(fields)
    return items


_obstacle_list.expected = "a list of obstacle mappings (may be empty)"
_MOTION, _SEGMENT_MOTION = _motion_check(False), _motion_check(True)

_MISSION = {"t_int": _Key(_POSITIVE, True), "intercept_radius": _Key(_POSITIVE)}
_PURSUER = {"start": _Key(_VEC2, True), "heading_deg": _Key(_RADIANS, attr="heading"),
            "v_max": _Key(_POSITIVE, True), "radius": _Key(_NONNEG)}
_WEIGHTS = {"w_d": _Key(_NONNEG, True), "w_v": _Key(_POSITIVE, True),
            "w_b": _Key(_NONNEG, True)}
_TARGET = {"radius": _Key(_NONNEG), "motion": _Key(_MOTION, True)}
_OBSTACLE = {"name": _Key(_text(r"\S.*", "a non-empty string"), True),
             "radius": _Key(_NONNEG), "margin": _Key(_POSITIVE, True),
             "w_b": _Key(_NONNEG), "motion": _Key(_MOTION, True)}
_SEGMENT = {"duration": _Key(_POSITIVE, True), "motion": _Key(_SEGMENT_MOTION, True)}
_SOLVER = {"nodes": _Key(_integer(4)), "method": _Key(_Registered("solver.method")),
           "max_starts": _Key(_integer(1)), "safety_epsilon": _Key(_POSITIVE),
           "tolerance": _Key(_POSITIVE),
           "backend": _Key(_Registered("solver.backend"))}
_INTENT = {"method": _Key(_Registered("controller.intent.method")),
           "degree": _Key(_integer(0)), "window": _Key(_integer(1)),
           "horizon": _Key(_POSITIVE), "process_noise": _Key(_NONNEG),
           "measurement_noise": _Key(_POSITIVE)}
_SCHEDULE_ENTRY = {"t": _Key(_NONNEG, True), "v_max": _Key(_POSITIVE),
                   "w_b": _Key(_weight_map)}
_CONTROLLER = {"mode": _Key(_Registered("controller.mode")),
               "replan_period": _Key(_POSITIVE), "sample_period": _Key(_POSITIVE),
               "intent": _Key(_section(IntentConfig, _INTENT, _check_intent)),
               "schedule": _Key(_schedule), "adaptive_rules": _Key(_BOOL),
               "early_replan": _Key(_BOOL), "replan_max_starts": _Key(_integer(1)),
               "min_horizon": _Key(_POSITIVE), "intercept_window": _Key(_NONNEG),
               "margin_inflation": _Key(_NONNEG)}
_PID = {"kp_v": _Key(_NONNEG), "ki_v": _Key(_NONNEG), "kd_v": _Key(_NONNEG),
        "kp_w": _Key(_NONNEG), "ki_w": _Key(_NONNEG), "kd_w": _Key(_NONNEG),
        "k_lateral": _Key(_NONNEG)}
_ROBOT = {"kind": _Key(_Registered("robot.kind")), "seed": _Key(_integer(0)),
          "camera_std": _Key(_NONNEG), "camera_latency": _Key(_NONNEG),
          "odometry_speed_std": _Key(_NONNEG),
          "odometry_turn_std_deg": _Key(_RADIANS_NONNEG, attr="odometry_turn_std"),
          "max_speed": _Key(_POSITIVE),
          "max_turn_rate_deg": _Key(_RADIANS_POSITIVE, attr="max_turn_rate"),
          "max_acceleration": _Key(_POSITIVE), "pid": _Key(_section(PIDGains, _PID)),
          "sim_step": _Key(_POSITIVE),
          "watchdog_timeout": _Key(_POSITIVE), "stop_deceleration": _Key(_POSITIVE),
          "link_timeout": _Key(_POSITIVE), "resend_period": _Key(_POSITIVE),
          "plan_window": _Key(_POSITIVE)}
_SCENARIO = {
    "name": _Key(_text(r"[a-z0-9_-]+", "a name matching [a-z0-9_-]+"), True),
    "description": _Key(_text(r"(?s).*", "a string")),
    "mission": _Key(_section(Mission, _MISSION), True),
    "pursuer": _Key(_section(Pursuer, _PURSUER), True),
    "weights": _Key(_section(Weights, _WEIGHTS), True),
    "target": _Key(_section(Target, _TARGET), True),
    "obstacles": _Key(_obstacle_list),
    "solver": _Key(_section(SolverConfig, _SOLVER)),
    "controller": _Key(_section(ControllerConfig, _CONTROLLER)),
    "robot": _Key(_section(RobotConfig, _ROBOT)),
}


# --------------------------------------------------------------- motion laws
# Builders take (mapping, path, segment); a law inside phases has no start of its own.

def _start(d, path, segment, key="start"):
    return (0.0, 0.0) if segment else _require(d, path, key, _VEC2)


def _static(d, path, segment):
    return Static(start=_start(d, path, segment, "position"))


def _linear(d, path, segment):
    at = lambda key: _join(path, key)  # noqa: E731
    acc = _ACCELERATION(d["acceleration"], at("acceleration")) if "acceleration" in d \
        else (0.0, 0.0)
    heading = None
    if "velocity" in d:
        if "speed" in d:
            raise _Invalid(at("speed"), "give either 'velocity' or 'speed' + 'heading_deg', "
                                        "not both")
        vel = _VEC2(d["velocity"], at("velocity"))
        if "heading_deg" in d:
            if math.hypot(*vel) > 0 or not isinstance(acc, float):
                raise _Invalid(at("heading_deg"), "goes with 'speed' (with 'velocity' it only "
                               "sets the direction of a scalar acceleration from [0, 0])")
            heading = _RADIANS(d["heading_deg"], at("heading_deg"))
    elif "speed" in d or "heading_deg" in d:
        given, missing = ("speed", "heading_deg") if "speed" in d else ("heading_deg", "speed")
        if missing not in d:
            raise _Invalid(at(missing), f"missing required key: {given!r} needs {missing!r}")
        heading = _RADIANS(d["heading_deg"], at("heading_deg"))
        speed = _NONNEG(d["speed"], at("speed"))
        vel = (speed * math.cos(heading), speed * math.sin(heading))
    else:
        raise _Invalid(at("velocity"), "missing required key, expected 'velocity: [vx, vy]' "
                                       "or 'speed' + 'heading_deg'")
    if isinstance(acc, float):              # a scalar along the initial direction of motion
        norm = math.hypot(*vel)
        if heading is None and norm == 0:
            raise _Invalid(at("acceleration"), "a scalar acceleration needs a direction, but "
                           "the velocity is [0, 0]; give [ax, ay] or add heading_deg")
        ux, uy = (math.cos(heading), math.sin(heading)) if heading is not None \
            else (vel[0] / norm, vel[1] / norm)
        acc = (acc * ux, acc * uy)
    return Linear(start=_start(d, path, segment), velocity=vel, acceleration=acc)


def _arc(d, path, segment):
    return Arc(start=_start(d, path, segment), speed=_require(d, path, "speed", _NONNEG),
               heading=_require(d, path, "heading_deg", _RADIANS),
               turn_rate=_require(d, path, "turn_rate_deg", _RADIANS))


def _waypoints(d, path, segment):
    at = _join(path, "points")
    raw = _require(d, path, "points", _nonempty_list("[t, x, y] points"))
    points = [_POINT(p, f"{at}[{i}]") for i, p in enumerate(raw)]
    if segment and points[0] != (0.0, 0.0, 0.0):
        raise _Invalid(f"{at}[0]", "inside phases, points are displacements from the segment "
                                   f"start: expected [0, 0, 0], got {show_value(raw[0])}")
    if points[0][0] != 0.0:
        raise _Invalid(f"{at}[0]", f"expected the first time t = 0, got {points[0][0]:g}")
    for i in range(1, len(points)):
        if points[i][0] <= points[i - 1][0]:
            raise _Invalid(f"{at}[{i}]", f"expected t strictly increasing, got "
                                         f"{points[i][0]:g} after {points[i - 1][0]:g}")
    return Waypoints(points=tuple(points))


def _phases(d, path, segment):
    start = _require(d, path, "start", _VEC2)
    raw = _require(d, path, "segments", _nonempty_list("{duration, motion} segments"))
    return Phases(start=start, segments=tuple(
        Phase(**_fields(item, f"{_join(path, 'segments')}[{i}]", _SEGMENT))
        for i, item in enumerate(raw)))


_LAWS = {  # type: (builder, keys besides 'type')
    "static": (_static, ("position",)),
    "linear": (_linear, ("start", "velocity", "speed", "heading_deg", "acceleration")),
    "arc": (_arc, ("start", "speed", "heading_deg", "turn_rate_deg")),
    "waypoints": (_waypoints, ("points",)),
    "phases": (_phases, ("start", "segments")),
}


def _motion_law(value, path: str, segment: bool) -> MotionLaw:
    """Build a motion law; ``segment`` for a law inside ``phases``."""
    d = _mapping(value, path, _MOTION.expected)
    kind = _require(d, path, "type", _choice(*_LAWS))
    build, keys = _LAWS[kind]
    if segment:
        if kind == "phases":
            raise _Invalid(_join(path, "type"), "phases cannot be nested inside phases")
        for key in ("start", "position"):
            if key in d:
                raise _Invalid(_join(path, key), "a phases segment starts where the previous "
                               f"one ended; remove {key!r} (set the phases' start instead)")
        keys = tuple(k for k in keys if k not in ("start", "position"))
    _known(d, path, ("type",) + keys)
    return build(d, path, segment)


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
        unless given), checked by :func:`check_feasible`.

    Raises
    ------
    ScenarioError
        On an unknown or missing key, a wrong type or value, or an
        infeasible scenario.
    """
    try:
        fields = _fields(data, "", _SCENARIO)
    except _Invalid as exc:
        raise ScenarioError(source, exc.path, exc.reason) from None
    w_b = fields["weights"].w_b
    fields["obstacles"] = tuple(Obstacle(**{"w_b": w_b, **obstacle})
                                for obstacle in fields.get("obstacles", ()))
    scenario = Scenario(**fields, source=None if source in (None, "") else Path(source))
    _check_closed_loop(scenario)
    check_feasible(scenario)
    return scenario


def _check_closed_loop(scenario: Scenario) -> None:
    """Cross-section checks of ``controller`` and ``robot``: schedule names and times, steps."""
    ctl, names = scenario.controller, [o.name for o in scenario.obstacles]

    def fail(path, reason):
        raise ScenarioError(scenario.source, path, reason)

    for i, entry in enumerate(ctl.schedule):
        if entry.t >= scenario.mission.t_int:
            fail(f"controller.schedule[{i}].t", f"expected t < mission.t_int "
                                                f"({scenario.mission.t_int:g}), got {entry.t:g}")
        for name, _ in entry.w_b:
            if name not in names:
                hint = difflib.get_close_matches(name, names, n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                fail(_join(f"controller.schedule[{i}].w_b", name),
                     f"unknown obstacle name{tip} (obstacles: {', '.join(names) or 'none'})")
    step = scenario.robot.sim_step
    for key in ("replan_period", "sample_period"):
        if step > getattr(ctl, key):
            fail("robot.sim_step", f"expected sim_step <= controller.{key} "
                                   f"({getattr(ctl, key):g}), got {step:g}")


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

    def fail(path, reason):
        raise ScenarioError(scenario.source, path, reason)

    def where(law, t, path):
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
            fail("pursuer.start", f"the start is inside the margin of obstacle {obs.name!r} "
                                  f"(obstacles[{i}]) at t = 0: centre distance {d0:.3g} m "
                                  f"<= margin {obs.margin:g} m")
        d1 = math.hypot(*(where(obs.motion, t_int, at) - goal))
        if d1 <= obs.margin:
            fail(f"obstacles[{i}].margin", f"the target at T_int = {t_int:g} s is inside the "
                                           f"margin of obstacle {obs.name!r}: centre distance "
                                           f"{d1:.3g} m <= margin {obs.margin:g} m")
    dist = math.hypot(*(goal - start))
    if dist >= v_max * t_int:
        fail("target.motion", f"target out of reach: needs {dist / t_int:.3g} m/s average "
                              f"({dist:.3g} m in {t_int:g} s), v_max is {v_max:g} m/s")
