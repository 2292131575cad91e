"""ArUco markers with OpenCV: the dictionary, printable marker images, detection.

The only place (with :mod:`.frames`, :mod:`.render`) that touches OpenCV, and only
inside functions: :func:`opencv` imports it, and says how to install it when it
is missing (``pip install 'pursuit-ocp[camera]'``), so ``import pursuit_ocp``
and everything else works without the ``camera`` extra.

Corners are in pixels, shape (4, 2), in the marker's own order: top-left,
top-right, bottom-right, bottom-left of the printed marker.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import CameraError
from ..scenario.config import CameraConfig

__all__ = ["opencv", "aruco_dictionary", "marker_image", "MarkerDetector"]


def opencv():
    """The ``cv2`` module, or :class:`~pursuit_ocp.errors.CameraError` saying how to get it."""
    try:
        import cv2
    except ImportError as exc:
        raise CameraError(
            f"the camera chain needs OpenCV: pip install 'pursuit-ocp[camera]' "
            f"(opencv-contrib-python-headless); import cv2 failed: {exc}"
        ) from None
    try:  # OpenCV's own warnings (e.g. a camera index that does not open) stay quiet:
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # errors are ours
    except AttributeError:
        pass
    if not hasattr(cv2, "aruco"):
        raise CameraError(
            "this OpenCV has no aruco module: install "
            "opencv-contrib-python-headless (pip install 'pursuit-ocp[camera]')"
        )
    return cv2


def aruco_dictionary(name: str):
    """The predefined ``cv2.aruco.Dictionary`` called ``name`` (e.g. ``'DICT_4X4_50'``)."""
    aruco = opencv().aruco
    code = getattr(aruco, name, None)
    if not isinstance(code, int):
        raise CameraError(f"OpenCV has no ArUco dictionary {name!r}")
    return aruco.getPredefinedDictionary(code)


def marker_image(
    dictionary: str, marker_id: int, pixels: int = 240, quiet_zone: float = 0.25
) -> np.ndarray:
    """A printable marker: black-and-white, with a white quiet zone around it.

    Parameters
    ----------
    dictionary : str
        ArUco dictionary name.
    marker_id : int
    pixels : int, optional
        Side of the marker itself (without the quiet zone), px.
    quiet_zone : float, optional
        Width of the white margin on each side, as a fraction of ``pixels``.

    Returns
    -------
    ndarray, shape (s, s), uint8
        ``s = pixels + 2 * round(quiet_zone * pixels)``.
    """
    cv2 = opencv()
    marker = cv2.aruco.generateImageMarker(
        aruco_dictionary(dictionary), int(marker_id), int(pixels)
    )
    pad = int(round(quiet_zone * pixels))
    return cv2.copyMakeBorder(marker, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)


class MarkerDetector:
    """Finds the markers of one dictionary in images (``cv2.aruco.ArucoDetector``).

    Parameters
    ----------
    camera : CameraConfig
        ``dictionary``, and ``intrinsics``/``distortion`` to undistort the corners.
    """

    def __init__(self, camera: CameraConfig):
        cv2 = opencv()
        self._cv2 = cv2
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self._detector = cv2.aruco.ArucoDetector(aruco_dictionary(camera.dictionary), params)
        self._k = None if camera.intrinsics is None else np.array(camera.intrinsics)
        self._dist = np.array(camera.distortion) if camera.distortion else None

    def detect(self, image: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """The markers in an image.

        Parameters
        ----------
        image : ndarray, shape (h, w) or (h, w, 3)
            Grey or BGR, uint8.

        Returns
        -------
        list of (int, ndarray of shape (4, 2))
            ``(marker id, corners)`` per detection, corners in pixels (undistorted
            when the camera has intrinsics); one id may appear more than once.
        """
        cv2 = self._cv2
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = self._detector.detectMarkers(grey)
        if ids is None:
            return []
        out = []
        for mid, c in zip(ids.ravel(), corners):
            c = np.asarray(c, dtype=float).reshape(4, 2)
            out.append((int(mid), self._undistort(c)))
        return out

    def _undistort(self, corners: np.ndarray) -> np.ndarray:
        if self._k is None:
            return corners
        pts = self._cv2.undistortPoints(corners.reshape(-1, 1, 2), self._k, self._dist, P=self._k)
        return np.asarray(pts, dtype=float).reshape(4, 2)


def read_image(path: str) -> Optional[np.ndarray]:
    """An image file as a uint8 array, or None when it cannot be read or decoded."""
    cv2 = opencv()
    try:
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        return None
    if image is None or image.size == 0:
        return None
    if image.dtype != np.uint8:
        image = cv2.convertScaleAbs(image, alpha=255.0 / max(float(image.max()), 1.0))
    if image.ndim == 3 and image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    return image
