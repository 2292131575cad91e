"""The region of interest of the closed loop (``controller.region_of_interest``).

Outside it an object is not measured (paper Sec. 2: an obstacle counts only
inside a "region of interest"; Sec. 6: "within current sensing range"). It is
a disc of ``radius`` m around the pursuer (the sensing range) or a polygon
fixed in the world (a camera's field of view); absent, the whole workspace.
Units: m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
import numpy.typing as npt
import shapely

from .checks import Invalid, Key, POSITIVE, described, fields, mapping
from .polygons import simple_polygon

__all__ = ["RegionOfInterest", "REGION"]


@dataclass(frozen=True)
class RegionOfInterest:
    """A disc around the pursuer (``radius``) or a world-fixed convex-or-not polygon.

    Attributes
    ----------
    radius : float or None
        m; set for a sensing range.
    polygon : tuple of (x, y)
        The field of view, m; empty for a sensing range.
    """

    radius: Optional[float] = None
    polygon: tuple[tuple[float, float], ...] = ()

    def contains(self, point: npt.ArrayLike, pursuer: npt.ArrayLike) -> bool:
        """Whether ``point`` (2,) is inside (boundary included) with the pursuer at
        ``pursuer`` (2,), m."""
        p = np.asarray(point, dtype=float)
        if self.radius is not None:
            return bool(np.hypot(*(p - np.asarray(pursuer, dtype=float))) <= self.radius)
        return bool(shapely.Polygon(self.polygon).covers(shapely.Point(float(p[0]), float(p[1]))))

    def describe(self) -> str:
        """One phrase for messages."""
        if self.radius is not None:
            return f"within {self.radius:g} m of the pursuer"
        return f"inside the {len(self.polygon)}-point field of view"


_KEYS = {"radius": Key(POSITIVE), "polygon": Key(simple_polygon)}


@described(
    "a mapping with one of radius (m, around the pursuer) or polygon (fixed)",
    lambda: {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            k: {"description": key.check.expected, **key.check.schema()} for k, key in _KEYS.items()
        },
        "oneOf": [{"required": ["radius"]}, {"required": ["polygon"]}],
    },
)
def REGION(value: Any, path: str) -> RegionOfInterest:
    """``controller.region_of_interest`` as a :class:`RegionOfInterest`."""
    mapping(value, path, REGION.expected)
    given = fields(value, path, _KEYS)
    if len(given) != 1:
        raise Invalid(
            path, f"expected exactly one of radius, polygon, got {', '.join(given) or 'none'}"
        )
    return RegionOfInterest(**given)
