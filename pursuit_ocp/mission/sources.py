"""Where the closed loop reads its measurements from: the measurement-source interface.

:func:`~pursuit_ocp.mission.loop.run_mission` collects the target and obstacle
measurements from one :class:`MeasurementSource`, after each control step:
``source.take(t)`` returns the :class:`~pursuit_ocp.mission.robot.Measurement` s
delivered by mission time ``t`` (s) and not yet returned, oldest first.

Implementations:

* :class:`RobotCamera`, the default: the measurements the robot delivers itself
  (:meth:`~pursuit_ocp.mission.robot.Robot.measurements`; the simulated unicycle's
  :class:`~pursuit_ocp.mission.camera.SimulatedCamera`, the UDP client's camera);
* :class:`~pursuit_ocp.mission.camera.SimulatedCamera` itself (its ``take``);
* the frame and live sources of :mod:`pursuit_ocp.camera` (ArUco markers in
  recorded frames, a video, or a camera device; the ``camera`` extra).

A source may also deliver measurements of kind ``'pursuer'`` (a marker on the
pursuer); the history ignores them. A :class:`RecordingSource` (one that keeps a
record of every detection, as the frame and live sources do) has its records added to
the result JSON as ``measurements`` and its summary as ``camera``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from .robot import Measurement, Robot

__all__ = ["MeasurementSource", "RecordingSource", "RobotCamera"]


@runtime_checkable
class MeasurementSource(Protocol):
    """Anything with ``take(t) -> list[Measurement]``."""

    def take(self, t: float) -> list[Measurement]:
        """The measurements delivered by mission time ``t`` (s), not yet returned, oldest
        first."""


@runtime_checkable
class RecordingSource(MeasurementSource, Protocol):
    """A source that also keeps a record of what it measured.

    Attributes
    ----------
    records : list of dict
        One per detection: ``t`` (s), the marker id, the plane position (m), the residual (m).
    """

    records: list[dict[str, Any]]

    def summary(self) -> dict[str, Any]:
        """Counts and figures of the whole run (frames read, detections, residuals)."""


class RobotCamera:
    """The robot's own measurements as a source (what the loop reads by default).

    Parameters
    ----------
    robot : Robot
    """

    def __init__(self, robot: Robot):
        self.robot = robot

    def take(self, t: float) -> list[Measurement]:
        """``robot.measurements()`` (delivered by the robot's clock; ``t`` is not needed)."""
        return self.robot.measurements()
