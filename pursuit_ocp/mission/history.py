"""The camera measurements a mission has received, per object, and the predictions from them.

:class:`MeasurementHistory` keeps, for the target and every obstacle, the
measurements in capture order (a measurement not newer than the last one of its
object, or of an object the scenario does not know, is ignored) and turns them
into :class:`~pursuit_ocp.mission.intent.Prediction` s with
:func:`~pursuit_ocp.mission.intent.predict`. Units: s, m.
"""

from __future__ import annotations

from typing import Iterable, Optional, Sequence

import numpy as np

from ..model.solution import FloatArray
from ..scenario.config import IntentConfig
from .intent import Prediction, predict
from .robot import Measurement

__all__ = ["MeasurementHistory", "TARGET"]

#: The history key ``(kind, name)`` of the target.
TARGET: tuple[str, str] = ("target", "")


class MeasurementHistory:
    """Measurement series of the target and of named obstacles.

    Parameters
    ----------
    obstacle_names : sequence of str
        The scenario's obstacles, in order (the order of the obstacle predictions).
    """

    def __init__(self, obstacle_names: Sequence[str]):
        self._obstacle_names = tuple(obstacle_names)
        self._series: dict[tuple[str, str], list[tuple[float, FloatArray]]] = {TARGET: []}
        self._series.update({("obstacle", name): [] for name in self._obstacle_names})

    def collect(self, measurements: Iterable[Measurement]) -> None:
        """Append the measurements of known objects that are newer than their last one."""
        for m in measurements:
            hist = self._series.get((m.kind, m.name))
            if hist is not None and (not hist or m.t > hist[-1][0]):
                hist.append((m.t, np.asarray(m.position, dtype=float)))

    def count(self, kind: str, name: str = "") -> int:
        """How many measurements of one object are in the history."""
        return len(self._series[(kind, name)])

    def last_time(self, kind: str, name: str = "") -> float:
        """Capture time of the newest measurement of one object, s (``-inf`` if none)."""
        h = self._series[(kind, name)]
        return h[-1][0] if h else float("-inf")

    def last_position(self, kind: str, name: str = "") -> Optional[FloatArray]:
        """The newest measured position of one object, shape (2,), m (None if none)."""
        h = self._series[(kind, name)]
        return np.asarray(h[-1][1], dtype=float) if h else None

    def series(self, kind: str, name: str = "") -> tuple[FloatArray, FloatArray]:
        """``(times (k,), positions (k, 2))`` of one object's measurements, s and m."""
        h = self._series[(kind, name)]
        return np.array([t for t, _ in h]), np.array([p for _, p in h]).reshape(-1, 2)

    def keys(self) -> tuple:
        """The ``(kind, name)`` of every object: the target, then the obstacles in order."""
        return tuple(self._series)

    def predictions(
        self, intent: IntentConfig, only: Optional[Sequence[str]] = None
    ) -> tuple[Prediction, tuple[Prediction, ...]]:
        """The target's prediction and the obstacles' (in scenario order) from the history;
        with ``only``, just those obstacles' (each must have been measured)."""

        def one(key: tuple[str, str]) -> Prediction:
            h = self._series[key]
            return predict([t for t, _ in h], [p for _, p in h], intent)

        names = (
            self._obstacle_names if only is None else [n for n in self._obstacle_names if n in only]
        )
        return one(TARGET), tuple(one(("obstacle", name)) for name in names)

    def as_arrays(self) -> dict[tuple[str, str], tuple[FloatArray, FloatArray]]:
        """``(kind, name) -> (times (k,), positions (k, 2))`` of everything collected, s and m."""
        return {k: self.series(*k) for k in self._series}
