"""The camera chain: ArUco markers in images -> the motion plane -> the closed loop.

An adapter package at the bridge's layer, for the optional ``camera`` extra
(``pip install 'pursuit-ocp[camera]'``: OpenCV contrib, headless). OpenCV is
imported only inside its functions, so importing this package (and
:mod:`pursuit_ocp`) works without it; using it without OpenCV raises
:class:`~pursuit_ocp.errors.CameraError` saying how to install it.

* :mod:`.markers`: dictionaries, printable markers, detection;
* :mod:`.geometry`: a detection on the plane (centre, residual, heading; numpy);
* :mod:`.frames`: recorded frames (folder, ``frames.csv``, video);
* :mod:`.source`: :class:`FrameSource` (replay), :class:`LiveSource` (a camera),
  both :class:`~pursuit_ocp.mission.sources.MeasurementSource` s, and
  :class:`MarkerPosedRobot`;
* :mod:`.render`: synthetic frames of a scenario (tests, dry runs).

See docs/camera.md.
"""

from .frames import Frames, open_frames
from .geometry import PlaneMarker, plane_marker, square_residual
from .markers import MarkerDetector, aruco_dictionary, marker_image, opencv
from .render import render_frame, render_mission_frames
from .source import FrameSource, LiveSource, MarkerPosedRobot, MarkerReader

__all__ = [
    "Frames",
    "open_frames",
    "PlaneMarker",
    "plane_marker",
    "square_residual",
    "MarkerDetector",
    "aruco_dictionary",
    "marker_image",
    "opencv",
    "render_frame",
    "render_mission_frames",
    "FrameSource",
    "LiveSource",
    "MarkerPosedRobot",
    "MarkerReader",
]
