"""Build the motion laws of a scenario (contract section 1.1) from their mappings.

:data:`LAWS` is the one list of motion types: each ``type`` with its builder,
its keys (besides ``type``) and their checkers, and which keys it requires.
The loader validates against it and the JSON Schema (:mod:`.schema`) is
generated from it. A builder takes ``(mapping, path, segment)``; a law inside
``phases`` (``segment``) has no start of its own and cannot be ``phases``.
"""

from __future__ import annotations

import copy
import math
from typing import Any, Callable, Mapping, NamedTuple, Optional, Union

from .checks import (
    ACCELERATION,
    NONNEG,
    POINT,
    POSITIVE,
    RADIANS,
    VEC2,
    Checker,
    Invalid,
    Key,
    Schema,
    choice,
    described,
    join,
    known,
    mapping,
    nonempty_list,
    require,
    section,
    show_value,
)
from .motion import Arc, Linear, MotionLaw, Phase, Phases, Static, Waypoints

__all__ = ["Law", "LAWS", "MOTION", "SEGMENT_MOTION", "law_schema"]

#: The keys a law inside ``phases`` must not have: it starts where the previous one ended.
_START_KEYS = ("start", "position")


def _start(
    d: Mapping[Any, Any], path: str, segment: bool, key: str = "start"
) -> tuple[float, float]:
    return (0.0, 0.0) if segment else require(d, path, key, VEC2)


def _static(d: Mapping[Any, Any], path: str, segment: bool) -> Static:
    return Static(start=_start(d, path, segment, "position"))


def _linear_velocity(
    d: Mapping[Any, Any], at: Callable[[str], str], acc: Union[float, tuple[float, float]]
) -> tuple[tuple[float, float], Optional[float]]:
    """``(velocity, heading or None)`` from 'velocity' or 'speed' + 'heading_deg'."""
    heading = None
    if "velocity" in d:
        if "speed" in d:
            raise Invalid(
                at("speed"), "give either 'velocity' or 'speed' + 'heading_deg', not both"
            )
        vel = VEC2(d["velocity"], at("velocity"))
        if "heading_deg" in d:
            if math.hypot(*vel) > 0 or not isinstance(acc, float):
                raise Invalid(
                    at("heading_deg"),
                    "goes with 'speed' (with 'velocity' it only "
                    "sets the direction of a scalar acceleration from [0, 0])",
                )
            heading = RADIANS(d["heading_deg"], at("heading_deg"))
    elif "speed" in d or "heading_deg" in d:
        given, missing = ("speed", "heading_deg") if "speed" in d else ("heading_deg", "speed")
        if missing not in d:
            raise Invalid(at(missing), f"missing required key: {given!r} needs {missing!r}")
        heading = RADIANS(d["heading_deg"], at("heading_deg"))
        speed = NONNEG(d["speed"], at("speed"))
        vel = (speed * math.cos(heading), speed * math.sin(heading))
    else:
        raise Invalid(
            at("velocity"),
            "missing required key, expected 'velocity: [vx, vy]' or 'speed' + 'heading_deg'",
        )
    return vel, heading


def _linear(d: Mapping[Any, Any], path: str, segment: bool) -> Linear:
    at = lambda key: join(path, key)  # noqa: E731
    acc = ACCELERATION(d["acceleration"], at("acceleration")) if "acceleration" in d else (0.0, 0.0)
    vel, heading = _linear_velocity(d, at, acc)
    if isinstance(acc, float):  # a scalar along the initial direction of motion
        norm = math.hypot(*vel)
        if heading is None and norm == 0:
            raise Invalid(
                at("acceleration"),
                "a scalar acceleration needs a direction, but "
                "the velocity is [0, 0]; give [ax, ay] or add heading_deg",
            )
        ux, uy = (
            (math.cos(heading), math.sin(heading))
            if heading is not None
            else (vel[0] / norm, vel[1] / norm)
        )
        acc = (acc * ux, acc * uy)
    return Linear(start=_start(d, path, segment), velocity=vel, acceleration=acc)


def _arc(d: Mapping[Any, Any], path: str, segment: bool) -> Arc:
    return Arc(
        start=_start(d, path, segment),
        speed=require(d, path, "speed", NONNEG),
        heading=require(d, path, "heading_deg", RADIANS),
        turn_rate=require(d, path, "turn_rate_deg", RADIANS),
    )


def _waypoints(d: Mapping[Any, Any], path: str, segment: bool) -> Waypoints:
    at = join(path, "points")
    raw = require(d, path, "points", _POINTS)
    points = [POINT(p, f"{at}[{i}]") for i, p in enumerate(raw)]
    if segment and points[0] != (0.0, 0.0, 0.0):
        raise Invalid(
            f"{at}[0]",
            "inside phases, points are displacements from the segment "
            f"start: expected [0, 0, 0], got {show_value(raw[0])}",
        )
    if points[0][0] != 0.0:
        raise Invalid(f"{at}[0]", f"expected the first time t = 0, got {points[0][0]:g}")
    for i in range(1, len(points)):
        if points[i][0] <= points[i - 1][0]:
            raise Invalid(
                f"{at}[{i}]",
                f"expected t strictly increasing, got {points[i][0]:g} after {points[i - 1][0]:g}",
            )
    return Waypoints(points=tuple(points))


def _phases(d: Mapping[Any, Any], path: str, segment: bool) -> Phases:
    start = require(d, path, "start", VEC2)
    raw = require(d, path, "segments", _SEGMENTS)
    return Phases(
        start=start,
        segments=tuple(
            _PHASE(item, f"{join(path, 'segments')}[{i}]") for i, item in enumerate(raw)
        ),
    )


def _motion_law(value: Any, path: str, segment: bool) -> MotionLaw:
    """Build a motion law; ``segment`` for a law inside ``phases``.

    Raises
    ------
    Invalid
        On an unknown type or key, a missing key or a bad value.
    """
    d = mapping(value, path, MOTION.expected)
    kind = require(d, path, "type", _TYPE)
    law = LAWS[kind]
    keys = tuple(law.keys)
    if segment:
        if kind == "phases":
            raise Invalid(join(path, "type"), "phases cannot be nested inside phases")
        for key in _START_KEYS:
            if key in d:
                raise Invalid(
                    join(path, key),
                    "a phases segment starts where the previous "
                    f"one ended; remove {key!r} (set the phases' start instead)",
                )
        keys = tuple(k for k in keys if k not in _START_KEYS)
    known(d, path, ("type",) + keys)
    return law.build(d, path, segment)


def _motion_check(segment: bool) -> Checker:
    definition = "segment_motion" if segment else "motion"

    @described(
        ("a motion law without start/position" if segment else "a motion law")
        + ": a mapping with a 'type' key",
        lambda: {"$ref": f"#/$defs/{definition}"},
    )
    def check(value: Any, path: str) -> MotionLaw:
        return _motion_law(value, path, segment)

    return check


class Law(NamedTuple):
    """One motion type: how it is built and which keys it takes.

    Attributes
    ----------
    build : callable
        ``build(mapping, path, segment) -> MotionLaw``.
    keys : dict of str to checker
        Its keys besides ``type``, in message order, with their checkers.
    required : tuple of str
        The keys it cannot do without (start keys only outside ``phases``).
    schema : dict
        A further JSON Schema rule between its keys (e.g. one of two ways to
        give a velocity), ``{}`` if none.
    """

    build: Callable[[Mapping[Any, Any], str, bool], MotionLaw]
    keys: dict[str, Checker]
    required: tuple[str, ...] = ()
    schema: Schema = {}


MOTION, SEGMENT_MOTION = _motion_check(False), _motion_check(True)
_POINTS = nonempty_list("[t, x, y] points", POINT)
_PHASE = section(Phase, {"duration": Key(POSITIVE, True), "motion": Key(SEGMENT_MOTION, True)})
_SEGMENTS = nonempty_list("{duration, motion} segments", _PHASE)
_LINEAR_VELOCITY = {  # 'velocity', or 'speed' + 'heading_deg', not both
    "anyOf": [{"required": ["velocity"]}, {"required": ["speed", "heading_deg"]}],
    "not": {"required": ["velocity", "speed"]},
}

LAWS = {
    "static": Law(_static, {"position": VEC2}, ("position",)),
    "linear": Law(
        _linear,
        {
            "start": VEC2,
            "velocity": VEC2,
            "speed": NONNEG,
            "heading_deg": RADIANS,
            "acceleration": ACCELERATION,
        },
        ("start",),
        _LINEAR_VELOCITY,
    ),
    "arc": Law(
        _arc,
        {"start": VEC2, "speed": NONNEG, "heading_deg": RADIANS, "turn_rate_deg": RADIANS},
        ("start", "speed", "heading_deg", "turn_rate_deg"),
    ),
    "waypoints": Law(_waypoints, {"points": _POINTS}, ("points",)),
    "phases": Law(_phases, {"start": VEC2, "segments": _SEGMENTS}, ("start", "segments")),
}
_TYPE = choice(*LAWS)


def law_schema(segment: bool) -> Schema:
    """The JSON Schema of a motion law: an if/then on ``type`` per entry of :data:`LAWS`.

    Parameters
    ----------
    segment : bool
        For a law inside ``phases``: no start keys, no ``phases`` type.
    """
    kinds = [kind for kind in LAWS if not (segment and kind == "phases")]
    cases = []
    for kind in kinds:
        law = LAWS[kind]
        keys = {k: c for k, c in law.keys.items() if not (segment and k in _START_KEYS)}
        then = {
            "properties": {
                "type": {"const": kind},
                **{k: {"description": c.expected, **c.schema()} for k, c in keys.items()},
            },
            "additionalProperties": False,
            **copy.deepcopy(law.schema),
        }
        required = [k for k in law.required if k in keys]
        if required:
            then["required"] = required
        cases.append(
            {"if": {"properties": {"type": {"const": kind}}, "required": ["type"]}, "then": then}
        )
    return {
        "description": (SEGMENT_MOTION if segment else MOTION).expected,
        "type": "object",
        "required": ["type"],
        "properties": {"type": {"type": "string", "enum": kinds}},
        "allOf": cases,
    }
