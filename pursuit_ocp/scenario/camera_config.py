"""Frozen configuration records of the overhead camera (``camera``; see docs/camera.md).

Plain data, built and validated by :mod:`pursuit_ocp.scenario.loader` and
:mod:`pursuit_ocp.scenario.camera`; :mod:`pursuit_ocp.scenario.config` re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

__all__ = ["CameraMarkers", "CameraConfig"]


@dataclass(frozen=True)
class CameraMarkers:
    """The ArUco marker id of each object (``camera.markers``; ids unique, >= 0).

    Attributes
    ----------
    target : int
    pursuer : int or None
        None: the pursuer carries no marker.
    obstacles : tuple of (str, int)
        ``(obstacle name, id)`` pairs; every name is an obstacle of the scenario.
    """

    target: int
    pursuer: Optional[int] = None
    obstacles: tuple[tuple[str, int], ...] = ()

    def objects(self) -> tuple[tuple[str, str, int], ...]:
        """``(kind, name, id)`` of every marked object: target, obstacles, then pursuer."""
        out = [("target", "", self.target)] + [("obstacle", n, i) for n, i in self.obstacles]
        if self.pursuer is not None:
            out.append(("pursuer", "", self.pursuer))
        return tuple(out)


@dataclass(frozen=True)
class CameraConfig:
    """An overhead camera watching ArUco markers (``camera``; see docs/camera.md).

    Attributes
    ----------
    dictionary : str
        The OpenCV ArUco dictionary name, e.g. ``'DICT_4X4_50'``.
    markers : CameraMarkers
    homography : tuple of 3 tuples of 3 floats
        Image ``(u, v, 1)`` (px) to plane ``(x, y, 1)`` (m), normalised to
        ``H[2][2] = 1``: as given, or fitted to ``calibration``.
    calibration : tuple of (u, v, x, y)
        The image/plane pairs the homography was fitted to (empty when given).
    marker_size : float or None
        Printed side length of the markers, m (None: unknown).
    intrinsics : tuple of 3 tuples of 3 floats, or None
        Camera matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` (px): corners are
        undistorted with it (and ``distortion``) before the homography.
    distortion : tuple of float
        OpenCV distortion coefficients (k1, k2, p1, p2[, k3, ...]); empty: none.
    """

    dictionary: str
    markers: CameraMarkers
    homography: tuple[tuple[float, ...], ...]
    calibration: tuple[tuple[float, ...], ...] = ()
    marker_size: Optional[float] = None
    intrinsics: Optional[tuple[tuple[float, ...], ...]] = None
    distortion: tuple[float, ...] = ()
