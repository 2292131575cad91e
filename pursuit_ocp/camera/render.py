"""Synthetic camera frames: markers drawn at known plane positions, seen through a homography.

For tests and dry runs of the camera chain without a camera:
:func:`render_frame` draws ArUco markers (with their white quiet zone) lying in
the motion plane into an image, through the inverse of ``camera.homography``
(plane -> image), supersampled and reduced (area average), then blurred
(Gaussian, ``blur`` px) and given pixel noise (``noise`` grey levels).
:func:`render_mission_frames` writes a scenario's target and obstacles, at
their true positions every ``controller.sample_period``, as a frame folder
(``004800.png`` is t = 4.8 s) that ``pursuit-solve --frames`` replays.

A real camera looking down on a plane whose frame is right-handed seen from
above has a mirroring homography (image v points down); give such a
homography, or the drawn markers are mirror images, which ArUco rejects.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, Optional, Union

import numpy as np

from ..scenario.config import Scenario
from ..scenario.homography import apply_homography
from .markers import marker_image, opencv

__all__ = ["render_frame", "render_mission_frames"]

_QUIET = 0.25  # white margin around each marker, fraction of its side


def _plane_square(centre, heading: float, side: float) -> np.ndarray:
    """Corners TL, TR, BR, BL (m) of a square whose left-to-right axis points along heading."""
    e = np.array([np.cos(heading), np.sin(heading)]) * side / 2
    n = np.array([-np.sin(heading), np.cos(heading)]) * side / 2
    c = np.asarray(centre, dtype=float)
    return np.array([c - e + n, c + e + n, c + e - n, c - e - n])


def render_frame(
    scenario: Scenario,
    markers: Mapping[int, tuple],
    size: tuple[int, int],
    *,
    marker_size: Optional[float] = None,
    blur: float = 0.8,
    noise: float = 4.0,
    rng: Optional[np.random.Generator] = None,
    supersample: int = 3,
    background: int = 190,
) -> np.ndarray:
    """One grey frame with markers lying in the plane.

    Parameters
    ----------
    scenario : Scenario
        Its ``camera`` section: dictionary, homography (image -> plane).
    markers : mapping of int to (x, y, heading)
        Marker id -> centre (m) and direction of its left-to-right axis (rad).
    size : (int, int)
        Image ``(width, height)``, px.
    marker_size : float, optional
        Side of the markers, m; default ``camera.marker_size``.
    blur : float, optional
        Gaussian blur sigma, px (0: none).
    noise : float, optional
        Std of additive pixel noise, grey levels.
    rng : numpy.random.Generator, optional
        For the noise (default: seeded with 0).
    supersample : int, optional
        Drawing resolution factor before the area-average reduction.
    background : int, optional
        Grey level of the floor.

    Returns
    -------
    ndarray, shape (height, width), uint8
    """
    cv2 = opencv()
    cam = scenario.camera
    assert cam is not None  # the scenario has a camera section (documented)
    side = cam.marker_size if marker_size is None else marker_size
    if side is None:
        raise ValueError("render_frame: give marker_size (the scenario's camera has none)")
    w, h = size
    k = int(supersample)
    to_image = np.linalg.inv(np.array(cam.homography))
    canvas = np.full((h * k, w * k), float(background), dtype=np.float32)
    for mid, (x, y, heading) in markers.items():
        img = marker_image(cam.dictionary, mid, pixels=96, quiet_zone=_QUIET).astype(np.float32)
        n = img.shape[0]
        src = np.array([[-0.5, -0.5], [n - 0.5, -0.5], [n - 0.5, n - 0.5], [-0.5, n - 0.5]])
        plane = _plane_square((x, y), heading, side * (1 + 2 * _QUIET))
        dst = apply_homography(to_image, plane) * k + (k - 1) / 2.0
        lo = np.maximum(np.floor(dst.min(axis=0)).astype(int) - 2, 0)
        hi = np.minimum(np.ceil(dst.max(axis=0)).astype(int) + 3, [w * k, h * k])
        if np.any(hi <= lo):
            continue  # outside the image
        m = cv2.getPerspectiveTransform(src.astype(np.float32), (dst - lo).astype(np.float32))
        box = (int(hi[0] - lo[0]), int(hi[1] - lo[1]))
        warped = cv2.warpPerspective(img, m, box, flags=cv2.INTER_LINEAR)
        mask = cv2.warpPerspective(np.ones_like(img), m, box, flags=cv2.INTER_LINEAR)
        region = canvas[lo[1] : hi[1], lo[0] : hi[0]]
        region[...] = region * (1 - mask) + warped * mask
    frame = cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA)
    if blur > 0:
        frame = cv2.GaussianBlur(frame, (0, 0), blur)
    rng = np.random.default_rng(0) if rng is None else rng
    frame = frame + noise * rng.standard_normal(frame.shape)
    return np.clip(np.rint(frame), 0, 255).astype(np.uint8)


def render_mission_frames(
    scenario: Scenario,
    folder: Union[str, Path],
    size: tuple[int, int],
    *,
    times=None,
    pursuer: Optional[Callable] = None,
    seed: int = 0,
    **options,
) -> list[tuple[float, dict]]:
    """Write the frames of a scenario's true motion as a frame folder.

    Parameters
    ----------
    scenario : Scenario
        With a ``camera`` section; its target and the obstacles it marks are drawn
        at their true positions (heading 0).
    folder : str or Path
        Created if needed; frames ``%06d.png`` named by their time in ms.
    size : (int, int)
        Image ``(width, height)``, px.
    times : array_like, optional
        Capture times, s; default ``0, T_s, 2 T_s, ... <= T_int`` (``T_s`` the
        ``controller.sample_period``).
    pursuer : callable, optional
        ``pursuer(t) -> (x, y, heading)``: draw the pursuer's marker there too.
    seed : int, optional
        Of the pixel noise.
    **options
        Passed to :func:`render_frame` (``marker_size``, ``blur``, ``noise``, ...).

    Returns
    -------
    list of (t, dict)
        Per frame: its time and ``{marker id: (x, y)}`` the true centres, m.
    """
    cv2 = opencv()
    cam = scenario.camera
    assert cam is not None  # the scenario has a camera section (documented)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if times is None:
        period, t_int = scenario.controller.sample_period, scenario.mission.t_int
        times = period * np.arange(int(np.floor(t_int / period + 1e-9)) + 1)
    laws = {cam.markers.target: scenario.target.motion}
    laws.update(
        {
            mid: o.motion
            for o in scenario.obstacles
            for name, mid in cam.markers.obstacles
            if name == o.name
        }
    )
    rng = np.random.default_rng(seed)
    truth = []
    for t in times:
        poses = {mid: (*np.asarray(law.position(t), dtype=float), 0.0) for mid, law in laws.items()}
        if pursuer is not None and cam.markers.pursuer is not None:
            poses[cam.markers.pursuer] = tuple(float(v) for v in pursuer(t))
        frame = render_frame(scenario, poses, size, rng=rng, **options)
        cv2.imwrite(str(folder / f"{int(round(t * 1000)):06d}.png"), frame)
        truth.append((float(t), {mid: np.array(p[:2]) for mid, p in poses.items()}))
    return truth
