"""Measurement sources from ArUco markers: recorded frames, a video, or a live camera.

Both sources implement :class:`~pursuit_ocp.mission.sources.MeasurementSource`
(``take(t)``) and share one reading step (:class:`MarkerReader`): detect the
markers (``cv2.aruco.ArucoDetector``), map each one's corners through the
scenario's ``camera.homography`` to the plane (:func:`.geometry.plane_marker`),
and report per object its position (m), the capture time (s) and the residual
(m). Bad input inside a recording is counted, never fatal:

* an unreadable frame is skipped and counted;
* two (or more) markers with one id in a frame are all dropped for that frame,
  and counted;
* a marker missing from a frame gives no measurement: the loop predicts on from
  the object's history, and logs it ``stale`` after ``controller.stale_after``.

:class:`FrameSource` replays a recording: a frame captured at ``t`` is delivered
``robot.camera_latency`` later, like the simulated camera's (the first frame at
the start: the mission waits for it). :class:`LiveSource` reads a camera device
(``cv2.VideoCapture(index)``; a video file path goes through the same code) once
every ``controller.sample_period`` of mission time, stamped with the mission
clock. :class:`MarkerPosedRobot` gives a robot the pose of the pursuer's marker.
"""

from __future__ import annotations

import math
from typing import Optional, Union

import numpy as np

from ..errors import CameraError
from ..mission.robot import Measurement, Robot
from ..scenario.config import Scenario
from .frames import Frames
from .geometry import plane_marker
from .markers import MarkerDetector, opencv

__all__ = ["MarkerReader", "FrameSource", "LiveSource", "MarkerPosedRobot"]

_EPS = 1e-9


class MarkerReader:
    """Frames in, measurements out (the step both sources share).

    Parameters
    ----------
    scenario : Scenario
        With a ``camera`` section.

    Attributes
    ----------
    records : list of dict
        One per frame and object seen: ``t`` (s), ``frame``, ``kind``, ``name``,
        ``marker`` (id), ``x``, ``y`` (m), ``residual`` (m); the pursuer's also
        ``heading`` (rad). The result JSON's ``measurements``.
    events : list of str
        Skipped frames and dropped duplicates, one line each.
    pursuer : tuple of (t, x, y, heading) or None
        The newest pursuer-marker pose (s, m, m, rad).
    """

    def __init__(self, scenario: Scenario):
        if scenario.camera is None:
            raise CameraError(
                f"{scenario.source or '<scenario>'}: the scenario has no camera "
                "section (dictionary, markers, homography); see docs/camera.md"
            )
        cam = scenario.camera
        marked = {name for name, _ in cam.markers.obstacles}
        for o in scenario.obstacles:
            if o.name not in marked:
                raise CameraError(
                    f"{scenario.source or '<scenario>'}: camera.markers.obstacles: "
                    f"no marker id for obstacle {o.name!r}: the camera must see "
                    "every obstacle"
                )
        self._detector = MarkerDetector(cam)
        self._h = np.array(cam.homography)
        self._size = cam.marker_size
        self._objects = {mid: (kind, name) for kind, name, mid in cam.markers.objects()}
        self.records: list[dict] = []
        self.events: list[str] = []
        self.pursuer: Optional[tuple] = None
        self.counts = {"frames": 0, "unreadable": 0, "duplicates_dropped": 0, "unknown_ids": 0}

    def read(self, t: float, label: str, image) -> list[Measurement]:
        """The measurements of one frame captured at ``t`` s (empty if unreadable)."""
        self.counts["frames"] += 1
        if image is None:
            self.counts["unreadable"] += 1
            self.events.append(f"t={t:7.3f} {label}: unreadable, skipped")
            return []
        found: dict = {}
        for mid, corners in self._detector.detect(image):
            found.setdefault(mid, []).append(corners)
        out = []
        for mid in sorted(found):
            if mid not in self._objects:
                self.counts["unknown_ids"] += 1
                continue
            if len(found[mid]) > 1:
                self.counts["duplicates_dropped"] += len(found[mid])
                self.events.append(
                    f"t={t:7.3f} {label}: {len(found[mid])} markers with id {mid}: all dropped"
                )
                continue
            kind, name = self._objects[mid]
            pm = plane_marker(self._h, found[mid][0], self._size)
            if not np.all(np.isfinite(pm.position)):
                continue
            rec = {
                "t": float(t),
                "frame": label,
                "kind": kind,
                "name": name,
                "marker": mid,
                "x": float(pm.position[0]),
                "y": float(pm.position[1]),
                "residual": pm.residual,
            }
            if kind == "pursuer":
                rec["heading"] = pm.heading
                self.pursuer = (float(t), *map(float, pm.position), pm.heading)
            self.records.append(rec)
            out.append(Measurement(float(t), kind, name, pm.position))
        return out

    def summary(self) -> dict:
        """Counts (frames, unreadable, duplicates_dropped, unknown_ids, detections) and the
        RMS residual of the detections (m, NaN without any)."""
        res = [r["residual"] for r in self.records]
        return {
            **self.counts,
            "detections": len(self.records),
            "residual_rms": float(np.sqrt(np.mean(np.square(res)))) if res else math.nan,
        }


class FrameSource(MarkerReader):
    """Replays recorded frames (:func:`~pursuit_ocp.camera.frames.open_frames`).

    Parameters
    ----------
    scenario : Scenario
        With a ``camera`` section.
    frames : Frames
    latency : float, optional
        Capture-to-delivery delay, s; default ``robot.camera_latency``.
    """

    def __init__(self, scenario: Scenario, frames: Frames, latency: Optional[float] = None):
        super().__init__(scenario)
        self.frames = frames
        self.latency = scenario.robot.camera_latency if latency is None else float(latency)
        self._first = True
        self._held: list[Measurement] = []

    def take(self, t: float) -> list[Measurement]:
        """Read every frame delivered by ``t`` s (capture time + latency; the first at once)."""
        out, self._held = self._held, []
        while True:
            tc = self.frames.peek_time()
            if tc is None or not (self._first or tc + self.latency <= t + _EPS):
                return out
            self._first = False
            frame = self.frames.next()
            assert frame is not None  # peek_time() gave its time
            out += self.read(*frame)

    def first_frame_misses(self) -> list[str]:
        """The marked target and obstacles not seen in the first frame, as ``'kind name (id
        N)'`` texts; reads that frame (it is then delivered at the start, as usual)."""
        if not self._first:
            raise RuntimeError("first_frame_misses: the first frame was already taken")
        self._held = self.take(0.0)  # delivered by the next take
        seen = {(m.kind, m.name) for m in self._held}
        return [
            f"{kind} {name!r} (marker {mid})".replace(" ''", "")
            for mid, (kind, name) in self._objects.items()
            if kind != "pursuer" and (kind, name) not in seen
        ]


class LiveSource(MarkerReader):
    """A camera device read once every ``period`` of mission time (the paper's lab set-up).

    Parameters
    ----------
    scenario : Scenario
        With a ``camera`` section.
    device : int or str
        ``cv2.VideoCapture`` argument: a camera index, or a video file (the same code
        path, for tests without a camera).
    period : float, optional
        Capture period, s; default ``controller.sample_period``.
    """

    def __init__(self, scenario: Scenario, device: Union[int, str], period: Optional[float] = None):
        super().__init__(scenario)
        cv2 = opencv()
        self._cap = cv2.VideoCapture(device)
        if not self._cap.isOpened():
            raise CameraError(f"--camera {device}: cannot open the camera (or video)")
        self.period = scenario.controller.sample_period if period is None else float(period)
        self._due = -math.inf
        self.device = device

    def take(self, t: float) -> list[Measurement]:
        """Grab and read a frame when one is due (every ``period``), stamped ``t`` s."""
        if t < self._due - _EPS:
            return []
        self._due = t + self.period
        ok, image = self._cap.read()
        return self.read(t, f"{self.device}@{t:.3f}s", image if ok else None)

    def close(self) -> None:
        """Release the device."""
        self._cap.release()


class MarkerPosedRobot(Robot):
    """A robot whose pose estimate is the newest pose of the pursuer's marker.

    Until the marker is first seen (or without a pursuer marker) the robot's own
    estimate is used. Everything else is the wrapped robot's.

    Parameters
    ----------
    robot : Robot
    source : MarkerReader
        A source whose ``pursuer`` attribute holds the marker pose.
    """

    def __init__(self, robot: Robot, source: MarkerReader):
        self.robot, self.source = robot, source
        self.max_speed, self.max_turn_rate = robot.max_speed, robot.max_turn_rate
        self.tracks_plans = robot.tracks_plans

    @property
    def time(self) -> float:
        return self.robot.time

    def pose(self) -> np.ndarray:
        seen = self.source.pursuer
        return self.robot.pose() if seen is None else np.array(seen[1:], dtype=float)

    def command(self, v: float, omega: float) -> tuple[float, float]:
        return self.robot.command(v, omega)

    def advance(self, dt: float) -> None:
        self.robot.advance(dt)

    def measurements(self) -> list[Measurement]:
        return self.robot.measurements()

    def true_state(self) -> np.ndarray:
        return self.robot.true_state()
