"""A detected marker on the motion plane: centre, heading and how square it is (numpy only).

The four corners (image px, marker order: top-left, top-right, bottom-right,
bottom-left) are mapped through the camera's homography to the plane (m). The
marker's position is the mean of the mapped corners (the centre of the square
on the plane, exact under perspective when the markers lie in the plane). Its
residual, the measurement's uncertainty, is the RMS distance (m) of the mapped
corners from the best-fit square: of side ``marker_size`` when it is known,
else of their own mean side length. Its heading is the direction of the
printed marker's left-to-right axis on the plane.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

from ..scenario.homography import apply_homography

__all__ = ["PlaneMarker", "plane_marker", "square_residual"]


class PlaneMarker(NamedTuple):
    """One detection on the plane.

    Attributes
    ----------
    position : ndarray, shape (2,)
        Centre, m.
    residual : float
        RMS distance of the corners from the best-fit square, m.
    heading : float
        Direction of the marker's left-to-right axis, rad.
    corners : ndarray, shape (4, 2)
        The mapped corners, m.
    """

    position: np.ndarray
    residual: float
    heading: float
    corners: np.ndarray


def square_residual(corners, size: Optional[float] = None) -> float:
    """RMS distance (m) of 4 corners from the best-fit square of side ``size``.

    Parameters
    ----------
    corners : array_like, shape (4, 2)
        In order around the square (either way round).
    size : float, optional
        The side, m; None: the corners' mean side length.

    Returns
    -------
    float
        The rotation (or reflection) and the centre are fitted (least squares);
        the square's scale is fixed.
    """
    p = np.asarray(corners, dtype=float).reshape(4, 2)
    if size is None:
        size = float(np.mean(np.hypot(*(p - np.roll(p, -1, axis=0)).T)))
    q = 0.5 * size * np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])
    c = p - p.mean(axis=0)
    u, _, vt = np.linalg.svd(q.T @ c)
    # orthogonal Procrustes: a rotation, or a reflection when the homography mirrors the
    # image (the corners then run the other way round), whichever fits
    fitted = q @ (u @ vt)
    return float(np.sqrt(np.mean(np.sum((c - fitted) ** 2, axis=1))))


def plane_marker(homography, corners_px, size: Optional[float] = None) -> PlaneMarker:
    """A detection's corners (px) mapped to the plane, with centre, residual and heading.

    Parameters
    ----------
    homography : array_like, shape (3, 3)
        Image -> plane.
    corners_px : array_like, shape (4, 2)
    size : float, optional
        ``camera.marker_size``, m.

    Returns
    -------
    PlaneMarker
    """
    p = apply_homography(homography, corners_px)
    centre = p.mean(axis=0)
    axis = (p[1] + p[2]) - (p[0] + p[3])  # left edge midpoint -> right edge midpoint
    heading = float(np.arctan2(axis[1], axis[0]))
    return PlaneMarker(centre, square_residual(p, size), heading, p)
