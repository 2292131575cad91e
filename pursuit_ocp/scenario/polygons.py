"""The simple-polygon checker of the scenario format: an obstacle's ``shape.polygon`` and the
region of interest's field of view (``controller.region_of_interest.polygon``)."""

from __future__ import annotations

from typing import Any

import shapely

from .checks import VEC2, Invalid, described, is_list, show_value

__all__ = ["simple_polygon"]


@described(
    "a simple polygon: a list of 3 or more [x, y] points, m",
    lambda: {"type": "array", "minItems": 3, "items": VEC2.schema()},
)
def simple_polygon(value: Any, path: str) -> tuple[tuple[float, float], ...]:
    """The points of a simple polygon (no self-intersection, a non-zero area): an
    obstacle's shape, and the region of interest's field of view."""
    if not is_list(value) or len(value) < 3:
        raise Invalid(path, f"expected {simple_polygon.expected}, got {show_value(value)}")
    points = tuple(VEC2(p, f"{path}[{i}]") for i, p in enumerate(value))
    ring = shapely.LinearRing(points)
    if not ring.is_simple:
        raise Invalid(path, "expected a simple polygon, got one whose edges cross")
    if shapely.Polygon(points).area <= 1e-12:
        raise Invalid(path, "expected a polygon of non-zero area, got collinear points")
    return points
