"""The exceptions of pursuit_ocp: one hierarchy under :class:`PursuitError`.

::

    PursuitError
    ├── LocatedError          a problem with a file: "<file>: <key.path>: <reason>"
    │   ├── ScenarioError     a scenario that is malformed or cannot have a solution (a ValueError)
    │   │   └── SweepError    a sweep file, or a sweep point that makes its base invalid
    │   └── StoreError        a sweep store that cannot be used
    ├── SolverError           a solver called wrongly (a ValueError naming the argument)
    ├── LinkError             the robot cannot be reached over its link (a RuntimeError)
    │   └── KeyFileError      a pre-shared key file that cannot be used (also a ValueError)
    ├── ClusterError          sweep workers that cannot be started or reached
    └── CameraError           frames, a video or a camera that cannot be used (a ValueError)

Non-convergence is never an exception: solvers return it as data
(``PlanResult.success``, ``status``, ``message``). Every message is one line.
This module is the bottom layer: it imports nothing of the package.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

__all__ = [
    "PursuitError",
    "LocatedError",
    "ScenarioError",
    "SweepError",
    "StoreError",
    "SolverError",
    "LinkError",
    "KeyFileError",
    "ClusterError",
    "CameraError",
]


class PursuitError(Exception):
    """Base of every exception pursuit_ocp raises on purpose; ``str(err)`` is one line."""


class LocatedError(PursuitError):
    """A problem with a file, at a key path.

    ``str(err)`` is one line, ``"<file>: <key.path>: <reason>"``; the key
    part is left out for problems with the file as a whole.

    Parameters
    ----------
    source : str or Path or None
        The file; None or ``''`` for data built in code (shown as ``'<scenario>'``).
    key_path : str
        Where the problem is, e.g. ``'obstacles[1].motion.speed'``, or ``''``.
    reason : str
        What was expected and what was found.

    Attributes
    ----------
    source, key_path, reason : str
        As given, each folded to one line.
    """

    def __init__(self, source: Optional[Union[str, Path]], key_path: str, reason: str):
        source = "<scenario>" if source in (None, "") else str(source)
        key_path, reason = (" ".join(str(x).split()) for x in (key_path, reason))  # one line
        super().__init__(source, key_path, reason)
        self.source, self.key_path, self.reason = source, key_path, reason

    def __str__(self) -> str:
        where = f"{self.key_path}: " if self.key_path else ""
        return f"{self.source}: {where}{self.reason}"


class ScenarioError(LocatedError, ValueError):
    """A scenario that is malformed or cannot have a solution (see :class:`LocatedError`)."""


class SweepError(ScenarioError):
    """A sweep file that is malformed, or a point that makes the base scenario invalid.

    ``str(err)`` is one line, ``"<sweep file>: <key.path>: <reason>"``.
    """


class StoreError(LocatedError):
    """A sweep store that cannot be used: not a database, in use by another run, unwritable."""


class SolverError(PursuitError, ValueError):
    """A solver or planner called with an argument it cannot take (the message names it)."""


class LinkError(PursuitError, RuntimeError):
    """The robot could not be reached, or its link failed (message: one line)."""


class KeyFileError(LinkError, ValueError):
    """A key file that is missing, unreadable or not exactly 32 bytes (message: one line)."""


class ClusterError(PursuitError, RuntimeError):
    """The sweep workers cannot be started or reached (Dask missing, no scheduler there)."""


class CameraError(PursuitError, ValueError):
    """Frames, a video, a camera device or a calibration that cannot be used, or OpenCV
    (the ``camera`` extra) missing (message: one line)."""
