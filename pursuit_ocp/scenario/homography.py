"""Plane homographies with numpy: from point pairs (calibration), applied to points.

The camera section of a scenario (:mod:`.camera`) maps image pixels ``(u, v)``
to the motion plane ``(x, y)`` (m) by a 3x3 homography ``H``::

    [x, y, 1]^T  ~  H [u, v, 1]^T

:func:`homography_from_pairs` is the direct linear transform with Hartley's
normalisation (exact for exact pairs, least squares for more than 4 noisy
ones); :func:`apply_homography` maps points. No OpenCV here: the core reads a
calibration without the ``camera`` extra.
"""

from __future__ import annotations

import numpy as np

__all__ = ["homography_from_pairs", "apply_homography", "normalised", "DegenerateCalibration"]

#: Relative singular-value floor below which point sets count as degenerate.
_RANK_TOL = 1e-9


class DegenerateCalibration(ValueError):
    """Fewer than 4 pairs, collinear points, or a singular result (message: one line)."""


def normalised(h) -> np.ndarray:
    """``H / H[2, 2]``, shape (3, 3) (the scale of a homography is arbitrary).

    Raises
    ------
    DegenerateCalibration
        If ``H[2, 2]`` is 0 (the image origin maps to infinity).
    """
    h = np.asarray(h, dtype=float).reshape(3, 3)
    if abs(h[2, 2]) < 1e-12 * np.abs(h).max():
        raise DegenerateCalibration("H[2][2] is 0: the image origin maps to infinity")
    return h / h[2, 2]


def _conditioner(points: np.ndarray) -> np.ndarray:
    """Similarity moving the points' centroid to 0 and their mean distance to sqrt(2)."""
    centre = points.mean(axis=0)
    spread = np.mean(np.hypot(*(points - centre).T))
    s = np.sqrt(2.0) / spread if spread > 0 else 1.0
    return np.array([[s, 0.0, -s * centre[0]], [0.0, s, -s * centre[1]], [0.0, 0.0, 1.0]])


def _collinear(points: np.ndarray) -> bool:
    centred = points - points.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    return sv[0] == 0 or sv[1] <= 1e-9 * sv[0]


def homography_from_pairs(image_points, plane_points) -> np.ndarray:
    """The homography mapping image points to plane points (direct linear transform).

    Parameters
    ----------
    image_points : array_like, shape (n, 2)
        ``(u, v)`` pixels, n >= 4.
    plane_points : array_like, shape (n, 2)
        ``(x, y)`` in the motion plane, m.

    Returns
    -------
    ndarray, shape (3, 3)
        Normalised to ``H[2, 2] = 1``.

    Raises
    ------
    DegenerateCalibration
        Fewer than 4 pairs, non-finite values, all image (or plane) points on
        one line, or a point set that does not fix a homography (e.g. 3 of 4
        points collinear).
    """
    img = np.asarray(image_points, dtype=float).reshape(-1, 2)
    pln = np.asarray(plane_points, dtype=float).reshape(-1, 2)
    if len(img) != len(pln) or len(img) < 4:
        raise DegenerateCalibration(f"need at least 4 image/plane point pairs, got {len(img)}")
    if not (np.all(np.isfinite(img)) and np.all(np.isfinite(pln))):
        raise DegenerateCalibration("a point is not a finite number")
    for what, pts in (("image", img), ("plane", pln)):
        if _collinear(pts):
            raise DegenerateCalibration(
                f"the {what} points are collinear: a homography "
                "needs 4 points, no 3 of them on one line"
            )
    ti, tp = _conditioner(img), _conditioner(pln)
    a = np.c_[img, np.ones(len(img))] @ ti.T
    b = np.c_[pln, np.ones(len(pln))] @ tp.T
    rows = []
    for (u, v, w), (x, y, z) in zip(a, b):
        rows.append([0, 0, 0, -z * u, -z * v, -z * w, y * u, y * v, y * w])
        rows.append([z * u, z * v, z * w, 0, 0, 0, -x * u, -x * v, -x * w])
    _, sv, vt = np.linalg.svd(np.array(rows))
    if sv[7] <= _RANK_TOL * sv[0]:  # 2n >= 8 rows: rank 8 fixes H
        raise DegenerateCalibration(
            "the point pairs do not fix a homography (3 of the points on one line?)"
        )
    h = np.linalg.solve(tp, vt[-1].reshape(3, 3) @ ti)
    h = normalised(h)
    if abs(np.linalg.det(h)) <= 1e-12 * np.abs(h).max() ** 3:
        raise DegenerateCalibration("the homography is singular")
    return h


def apply_homography(h, points) -> np.ndarray:
    """Map points through a homography.

    Parameters
    ----------
    h : array_like, shape (3, 3)
    points : array_like, shape (n, 2)

    Returns
    -------
    ndarray, shape (n, 2)
        ``inf``/``nan`` where a point maps to infinity.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    q = np.c_[p, np.ones(len(p))] @ np.asarray(h, dtype=float).T
    with np.errstate(divide="ignore", invalid="ignore"):
        return q[:, :2] / q[:, 2:3]
