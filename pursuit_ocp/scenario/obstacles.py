"""The checkers of ``obstacles[i].shape`` and ``clearance``, and the resolution of a shaped
obstacle into its representative circle (see :mod:`.shapes`).

A shaped obstacle's ``radius`` is its representative circle's r_obs (so
giving both ``radius`` and ``shape`` is bad input), its ``motion`` the circle
centre's law (:class:`.shapes.ShapeCentre`; the given law, which moves the
body frame, is kept as ``reference``), and ``clearance`` (m, the gap wanted
between the two bodies) may replace ``margin``: margin = r_obs + r_pursuer +
clearance.
"""

from __future__ import annotations

import math
from typing import Any


from .checks import (
    RADIANS,
    Invalid,
    Key,
    checker,
    described,
    fields,
    is_list,
    join,
    mapping,
)
from .config import Obstacle
from .polygons import simple_polygon
from .shapes import ORIENTATIONS, Shape, ShapeCentre

__all__ = ["SHAPE", "obstacle_from_fields", "OBSTACLE_SCHEMA_RULES"]

_SIZE = checker(
    "[s1, s2], a list of 2 finite numbers > 0",
    lambda v: (
        is_list(v)
        and len(v) == 2
        and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0
            for x in v
        )
    ),
    lambda v: (float(v[0]), float(v[1])),
    schema={
        "type": "array",
        "items": {"type": "number", "exclusiveMinimum": 0},
        "minItems": 2,
        "maxItems": 2,
    },
)
_ORIENTATION = checker(
    "one of " + ", ".join(map(repr, ORIENTATIONS)),
    lambda v: isinstance(v, str) and v in ORIENTATIONS,
    options=ORIENTATIONS,
    schema={"type": "string", "enum": list(ORIENTATIONS)},
)


_SHAPE_KEYS = {
    "polygon": Key(simple_polygon),
    "box": Key(_SIZE),
    "ellipse": Key(_SIZE),
    "orientation": Key(_ORIENTATION),
    "orientation_deg": Key(RADIANS),
}
_KINDS = ("polygon", "box", "ellipse")


def _shape_schema() -> dict[str, Any]:
    props = {
        k: {"description": key.check.expected, **key.check.schema()}
        for k, key in _SHAPE_KEYS.items()
    }
    props["box"]["description"] = "[length, width], full side lengths, m"
    props["ellipse"]["description"] = "[a, b], semi-axes, m"
    return {
        "type": "object",
        "properties": props,
        "additionalProperties": False,
        "oneOf": [{"required": [k]} for k in _KINDS],
    }


@described(
    "a mapping with one of polygon, box, ellipse and optional orientation, orientation_deg",
    _shape_schema,
)
def SHAPE(value: Any, path: str) -> Shape:
    """``obstacles[i].shape`` as a :class:`Shape` (its circle computed)."""
    mapping(value, path, SHAPE.expected)
    given = fields(value, path, _SHAPE_KEYS)
    kinds = [k for k in _KINDS if k in given]
    if len(kinds) != 1:
        raise Invalid(
            path, f"expected exactly one of polygon, box, ellipse, got {', '.join(kinds) or 'none'}"
        )
    return Shape.make(
        kinds[0],
        given[kinds[0]],
        given.get("orientation", "fixed"),
        given.get("orientation_deg", 0.0),
    )


#: JSON Schema rules between an obstacle's keys (added to its ``fields_schema``).
OBSTACLE_SCHEMA_RULES: dict[str, Any] = {
    "allOf": [
        {"not": {"required": ["radius", "shape"]}},
        {"not": {"required": ["margin", "clearance"]}},
        {"anyOf": [{"required": ["margin"]}, {"required": ["clearance"]}]},
        {"if": {"required": ["clearance"]}, "then": {"required": ["shape"]}},
    ]
}


def obstacle_from_fields(
    kw: dict[str, Any], path: str, w_b: float, pursuer_radius: float
) -> Obstacle:
    """An :class:`Obstacle` from its validated keys.

    Parameters
    ----------
    kw : dict
        The field kwargs of one obstacle (``shape`` already a :class:`Shape`).
    path : str
        Its key path, e.g. ``'obstacles[0]'``.
    w_b : float
        The default steering weight (``weights.w_b``).
    pursuer_radius : float
        m, for ``clearance``.

    Raises
    ------
    Invalid
        For ``radius`` with ``shape``, ``margin`` with ``clearance``, neither,
        or ``clearance`` without ``shape``.
    """
    kw = {"w_b": w_b, **kw}
    shape, clearance = kw.get("shape"), kw.pop("clearance", None)
    if shape is not None and "radius" in kw:
        raise Invalid(
            join(path, "radius"),
            "give either radius or shape, not both (a shaped "
            f"obstacle's radius is its representative circle's, {shape.radius:.4g} m)",
        )
    if clearance is not None and "margin" in kw:
        raise Invalid(join(path, "clearance"), "give either margin or clearance, not both")
    if clearance is not None and shape is None:
        raise Invalid(
            join(path, "clearance"),
            "clearance needs a shape (margin = r_obs + pursuer radius + clearance)",
        )
    if clearance is None and "margin" not in kw:
        raise Invalid(
            join(path, "margin"),
            "missing required key, expected a finite number > 0"
            " (or clearance, for a shaped obstacle)",
        )
    if shape is None:
        return Obstacle(**kw)
    law = kw["motion"]
    kw.update(
        radius=shape.radius,
        reference=law,
        clearance=clearance,
        motion=law if shape.centre == (0.0, 0.0) else ShapeCentre(law, shape),
    )
    if clearance is not None:
        kw["margin"] = shape.radius + pursuer_radius + clearance
    return Obstacle(**kw)
