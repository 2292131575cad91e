"""What the closed loop sees: the region of interest and which obstacles are in the plan.

With ``controller.region_of_interest`` (:class:`~pursuit_ocp.scenario.region.RegionOfInterest`)
a measurement outside the region is not made: :meth:`RegionFilter.admit` drops it,
and the object's prediction ages. Each crossing is logged: ``roi-enter:`` when an
object is first measured inside after being outside (or unseen; objects seen in
the mission's first frame are in view from the start, no event), ``roi-exit:``
when it is outside again. An obstacle is in the plan (:meth:`RegionFilter.in_plan`)
from its first measurement until it has gone unseen for ``controller.stale_after``
(the loop logs that ``stale:``); seen again, it is back. The target is never
dropped from the plan: it is predicted on from its history and flagged
``stale:``; the mission's first frame is always taken to see it (the mission starts
knowing where its target is), wherever it is.

Without a region nothing is dropped and every obstacle is always in the plan:
the loop behaves as it did before regions existed. Units: s, m.
"""

from __future__ import annotations

import math
from typing import Iterable, Optional

import numpy as np

from ..scenario.region import RegionOfInterest
from .events import Note
from .history import MeasurementHistory
from .robot import Measurement

__all__ = ["RegionFilter", "describe_object"]

_EPS = 1e-9


def describe_object(key: tuple[str, str]) -> str:
    """``'the target'`` or ``"obstacle 'name'"`` for log lines."""
    return "the target" if key[0] == "target" else f"obstacle {key[1]!r}"


class RegionFilter:
    """The region of interest of one mission (None: the whole workspace).

    Parameters
    ----------
    region : RegionOfInterest or None
    stale_after : float
        s.
    """

    def __init__(self, region: Optional[RegionOfInterest], stale_after: float):
        self.region, self.stale_after = region, stale_after
        self._inside: dict[tuple[str, str], bool] = {}
        self._started = False

    def admit(
        self, measurements: Iterable[Measurement], pursuer: np.ndarray, t: float
    ) -> tuple[list[Measurement], list[Note]]:
        """The measurements made inside the region, and the ``roi-`` log notes.

        Parameters
        ----------
        measurements : iterable of Measurement
        pursuer : ndarray, shape (2,)
            The pursuer's position estimate, m (the centre of a sensing range).
        t : float
            Mission time, s (unused; for symmetry with the log).
        """
        ms = list(measurements)
        first, self._started = not self._started, True
        if self.region is None:
            return ms, []
        kept: list[Measurement] = []
        notes: list[Note] = []
        for m in ms:
            key = (m.kind, m.name)
            if m.kind not in ("target", "obstacle"):
                kept.append(m)
                continue
            inside = self.region.contains(m.position, pursuer)
            was = self._inside.get(key)
            if inside and not was and not (first and was is None):
                notes.append(
                    Note(
                        "roi-enter",
                        f"roi-enter: {describe_object(key)} measured at "
                        f"({m.position[0]:.2f}, {m.position[1]:.2f}) m, "
                        f"{self.region.describe()}",
                        {"object": key[0], "name": key[1]},
                    )
                )
            elif not inside and was:
                notes.append(
                    Note(
                        "roi-exit",
                        f"roi-exit: {describe_object(key)} left the region of interest "
                        "(not measured; its prediction ages)",
                        {"object": key[0], "name": key[1]},
                    )
                )
            self._inside[key] = inside
            if inside or (first and m.kind == "target"):  # the mission starts knowing it
                kept.append(m)
        return kept, notes

    def watched(self, key: tuple[str, str], history: MeasurementHistory) -> bool:
        """Whether the stale rule watches ``key``: with a region, only objects seen once."""
        return self.region is None or math.isfinite(history.last_time(*key))

    def in_plan(
        self, history: MeasurementHistory, names: Iterable[str], t: float
    ) -> Optional[tuple[str, ...]]:
        """The obstacles the plan accounts for at ``t`` s (None: all, without a region)."""
        if self.region is None:
            return None
        return tuple(
            n for n in names if t - history.last_time("obstacle", n) <= self.stale_after + _EPS
        )
