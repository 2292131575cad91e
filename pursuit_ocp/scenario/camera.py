"""The loader's tables of the scenario's ``camera`` section (an overhead camera and markers).

::

    camera:
      dictionary: DICT_4X4_50                 # an OpenCV ArUco dictionary name
      markers: {pursuer: 0, target: 1, obstacles: {crosser: 2}}
      homography: [[h11, h12, h13], [h21, h22, h23], [h31, h32, h33]]   # (u, v, 1) -> plane
      # or instead: calibration: [[u, v, x, y], ...]   (>= 4 pairs, no 3 points on a line)
      marker_size: 0.15                       # optional, m
      intrinsics: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]   # optional, px
      distortion: [k1, k2, p1, p2, k3]        # optional, with intrinsics

Every value is checked here, once; the obstacle names of ``markers.obstacles``
are checked against the scenario by :func:`check_camera_names`. The dictionary
names are written out (the core does not import OpenCV). The checkers carry
their schema fragments (:mod:`.checks`), so the JSON Schema covers the section.
"""

from __future__ import annotations

import difflib
import math
import numbers
from typing import Any, Optional

import numpy as np

from .checks import (
    POSITIVE,
    Invalid,
    Key,
    Schema,
    checker,
    described,
    fields,
    fields_schema,
    is_list,
    join,
    mapping,
    show_value,
)
from .config import CameraConfig, CameraMarkers
from .homography import DegenerateCalibration, homography_from_pairs, normalised

__all__ = ["ARUCO_DICTIONARIES", "ARUCO_SIZES", "CAMERA", "CAMERA_KEYS", "check_camera_names"]

#: The predefined ArUco dictionaries of OpenCV (``cv2.aruco.<name>``) and their sizes
#: (marker ids run from 0 to size - 1).
ARUCO_SIZES = {
    **{f"DICT_{b}X{b}_{n}": n for b in (4, 5, 6, 7) for n in (50, 100, 250, 1000)},
    "DICT_ARUCO_ORIGINAL": 1024,
    "DICT_APRILTAG_16h5": 30,
    "DICT_APRILTAG_25h9": 35,
    "DICT_APRILTAG_36h10": 2320,
    "DICT_APRILTAG_36h11": 587,
    "DICT_ARUCO_MIP_36h12": 250,
}
ARUCO_DICTIONARIES = tuple(ARUCO_SIZES)


def _real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) and math.isfinite(v)


_ID_SCHEMA: Schema = {"type": "integer", "minimum": 0}


@described("a marker id (an integer >= 0)", lambda: dict(_ID_SCHEMA))
def _marker_id(value: Any, path: str) -> int:
    if (
        isinstance(value, numbers.Integral)
        and not isinstance(value, (bool, np.bool_))
        and int(value) >= 0
    ):
        return int(value)
    raise Invalid(path, f"expected a marker id (an integer >= 0), got {show_value(value)}")


@described(
    "a mapping {target: id, pursuer: id, obstacles: {name: id}}",
    lambda: {
        "type": "object",
        "required": ["target"],
        "additionalProperties": False,
        "properties": {
            "target": dict(_ID_SCHEMA),
            "pursuer": dict(_ID_SCHEMA),
            "obstacles": {"type": "object", "additionalProperties": dict(_ID_SCHEMA)},
        },
    },
)
def _markers(value: Any, path: str) -> CameraMarkers:
    """``{target: id, pursuer: id, obstacles: {name: id}}`` with every id unique."""
    mapping(value, path, _markers.expected)
    data = fields(
        value,
        path,
        {
            "target": Key(_marker_id, True),
            "pursuer": Key(_marker_id),
            "obstacles": Key(_obstacle_ids),
        },
    )
    seen: dict[int, str] = {}
    for key, mid in [
        (join(path, "target"), data["target"]),
        (join(path, "pursuer"), data.get("pursuer")),
    ] + [(join(join(path, "obstacles"), n), i) for n, i in data.get("obstacles", ())]:
        if mid is None:
            continue
        if mid in seen:
            raise Invalid(
                key, f"marker id {mid} is also {seen[mid]}: each object needs its own marker id"
            )
        seen[mid] = key
    return CameraMarkers(**data)


@described(
    "a mapping {obstacle name: marker id}",
    lambda: {"type": "object", "additionalProperties": dict(_ID_SCHEMA)},
)
def _obstacle_ids(value: Any, path: str) -> tuple[tuple[str, int], ...]:
    mapping(value, path, "a mapping {obstacle name: marker id}")
    return tuple((str(k), _marker_id(v, join(path, k))) for k, v in value.items())


def _rows(n_rows, n_cols):
    """Rule of an ``n_rows`` x ``n_cols`` matrix of finite numbers (``n_rows`` None: >= 4)."""

    def ok(v):
        return (
            is_list(v)
            and (len(v) == n_rows if n_rows else len(v) >= 4)
            and all(is_list(r) and len(r) == n_cols and all(map(_real, r)) for r in v)
        )

    row = {"type": "array", "items": {"type": "number"}, "minItems": n_cols, "maxItems": n_cols}
    schema = {"type": "array", "items": row, "minItems": n_rows or 4}
    if n_rows:
        schema["maxItems"] = n_rows
    return ok, schema


def _matrix_checker(expected, n_rows, n_cols):
    ok, schema = _rows(n_rows, n_cols)
    return checker(
        expected, ok, lambda v: tuple(tuple(float(x) for x in r) for r in v), schema=schema
    )


_MATRIX3 = _matrix_checker("a 3x3 matrix of finite numbers (a list of 3 rows of 3)", 3, 3)
_PAIRS = _matrix_checker("a list of at least 4 [u, v, x, y] rows of finite numbers", None, 4)


@described("a non-singular 3x3 matrix of finite numbers, image (u, v, 1) -> plane", _MATRIX3.schema)
def _homography(value: Any, path: str) -> tuple[tuple[float, ...], ...]:
    h = _MATRIX3(value, path)
    m = np.array(h)
    if abs(np.linalg.det(m)) <= 1e-12 * np.abs(m).max() ** 3:
        raise Invalid(path, "expected a non-singular 3x3 homography, got a singular matrix")
    try:
        return _as_tuple(normalised(m))
    except DegenerateCalibration as exc:
        raise Invalid(path, f"expected a homography with H[2][2] != 0: {exc}") from None


@described(_PAIRS.expected + ", no 3 points on one line", _PAIRS.schema)
def _calibration(value: Any, path: str) -> Any:
    pairs = _PAIRS(value, path)
    a = np.array(pairs)
    try:
        homography_from_pairs(a[:, :2], a[:, 2:])
    except DegenerateCalibration as exc:
        raise Invalid(path, f"degenerate calibration: {exc}") from None
    return pairs


@described("a camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]] (px)", _MATRIX3.schema)
def _intrinsics(value: Any, path: str) -> Any:
    k = _MATRIX3(value, path)
    if not (k[0][0] > 0 and k[1][1] > 0 and k[1][0] == 0 and k[2] == (0.0, 0.0, 1.0)):
        raise Invalid(
            path,
            "expected a camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]] "
            f"with fx, fy > 0, got {show_value(value)}",
        )
    return k


_DISTORTION = checker(
    "a list of 4, 5, 8, 12 or 14 finite distortion coefficients (k1, k2, p1, p2, k3, ...)",
    lambda v: is_list(v) and len(v) in (4, 5, 8, 12, 14) and all(map(_real, v)),
    lambda v: tuple(float(x) for x in v),
    schema={"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 14},
)


@described(
    "an OpenCV ArUco dictionary name, e.g. DICT_4X4_50",
    lambda: {"type": "string", "enum": list(ARUCO_DICTIONARIES)},
)
def _dictionary(value: Any, path: str) -> str:
    if isinstance(value, str) and value in ARUCO_DICTIONARIES:
        return value
    hint = difflib.get_close_matches(str(value), ARUCO_DICTIONARIES, n=1)
    tip = f"; did you mean {hint[0]!r}?" if hint else ""
    raise Invalid(
        path,
        f"expected an OpenCV ArUco dictionary name (DICT_4X4_50, ..., "
        f"DICT_ARUCO_ORIGINAL), got {show_value(value)}{tip}",
    )


def _as_tuple(m) -> tuple:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(m))


#: The keys of the ``camera`` section.
CAMERA_KEYS = {
    "dictionary": Key(_dictionary, True),
    "markers": Key(_markers, True),
    "homography": Key(_homography),
    "calibration": Key(_calibration),
    "marker_size": Key(POSITIVE),
    "intrinsics": Key(_intrinsics),
    "distortion": Key(_DISTORTION),
}


@described("a mapping with keys " + ", ".join(CAMERA_KEYS), lambda: _camera_schema())
def CAMERA(value: Any, path: str) -> CameraConfig:
    """Checker of the ``camera`` section: a :class:`~.config.CameraConfig`."""
    data = fields(value, path, CAMERA_KEYS)
    given = [k for k in ("homography", "calibration") if k in data]
    if len(given) != 1:
        raise Invalid(
            join(path, "homography"),
            "expected exactly one of homography and "
            f"calibration, got {' and '.join(given) if given else 'neither'}",
        )
    if "calibration" in data:
        a = np.array(data["calibration"])
        data["homography"] = _as_tuple(homography_from_pairs(a[:, :2], a[:, 2:]))
    size = ARUCO_SIZES[data["dictionary"]]
    for kind, name, mid in data["markers"].objects():
        if mid >= size:
            key = (
                join(join(join(path, "markers"), "obstacles"), name)
                if name
                else join(join(path, "markers"), kind)
            )
            raise Invalid(
                key,
                f"expected a marker id below {size} (the size of {data['dictionary']}), got {mid}",
            )
    if "distortion" in data and "intrinsics" not in data:
        raise Invalid(
            join(path, "distortion"), "distortion needs intrinsics (the camera matrix) too"
        )
    return CameraConfig(**data)


def _camera_schema() -> Schema:
    schema = fields_schema(CAMERA_KEYS)
    schema["oneOf"] = [{"required": ["homography"]}, {"required": ["calibration"]}]
    return schema


def check_camera_names(
    camera: Optional[CameraConfig], obstacle_names: list[str]
) -> Optional[tuple[str, str]]:
    """The obstacle names of ``camera.markers.obstacles`` that are not obstacles.

    Returns
    -------
    (key path, reason) or None
    """
    if camera is None:
        return None
    for name, _ in camera.markers.obstacles:
        if name not in obstacle_names:
            hint = difflib.get_close_matches(name, list(obstacle_names), n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            return (
                join("camera.markers.obstacles", name),
                f"unknown obstacle name{tip} (obstacles: {', '.join(obstacle_names) or 'none'})",
            )
    return None
