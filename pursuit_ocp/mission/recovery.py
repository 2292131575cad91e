"""The margins and the end point of a replan: inflated, never shrunk to make it feasible.

* :func:`planning_margins` -- each margin plus ``controller.tracking_allowance`` and
  the chance radius (``controller.risk``) of the obstacle's predicted position at the
  route's closest approach to it (the uncertainty where the margin matters), or one
  replan period ahead if that is sooner: a plan is flown only until the next replan,
  which predicts on newer data (the safety layer checks what is actually flown).
* :func:`recovery_margins` -- the inflation gives way to the replan's ends (never
  the nominal margin to its end); a replan that starts inside a margin may not bring
  the robot closer: that margin is the current clearance (less 2 mm, so the start is
  strictly feasible) for this replan, and the next replans grow it back as the robot
  gets out. It is never set below the current clearance.
* :func:`safe_terminal` -- when the predicted target end lies inside a margin, an
  interception at T_int cannot be safe: the plan ends at the nearest safe point
  (the end pushed radially out of every such margin), blended in over the last
  :data:`END_BLEND` s of the target's prediction, and the outcome may be ``missed``.
* :func:`reachable_terminal` -- likewise when the predicted end is out of reach: the
  plan ends at the reachable point nearest it instead of the replan being skipped.

Units: s, m.
"""

from __future__ import annotations

from typing import Callable, Optional, Sequence

import numpy as np

from ..model.solution import FloatArray
from ..scenario.config import Scenario
from .events import Note
from .uncertainty import Spread, chance_radius

__all__ = [
    "planning_margins",
    "recovery_margins",
    "safe_terminal",
    "reachable_terminal",
    "END_BLEND",
    "RECOVERY_SLACK",
    "REACH_SHARE",
]

#: The moved end point is blended into the target's prediction over this last stretch, s.
END_BLEND = 1.0
#: A recovering replan's margin sits this far below the current clearance, m.
RECOVERY_SLACK = 2e-3
#: Share of the saturation speed a straight run to the plan's end may need (the rest is
#: room for turning and the speed barrier); a farther end is pulled within it.
REACH_SHARE = 0.85
#: How far outside a margin the moved end point is put, m.
_END_SPARE = 0.02


def planning_margins(
    scenario: Scenario,
    route_t: FloatArray,
    route: FloatArray,
    obstacles: Sequence[Callable[[FloatArray], FloatArray]],
    margins: FloatArray,
    spreads: Optional[Sequence[Spread]],
) -> FloatArray:
    """The margins a replan plans with, shape (m,), m (see the module).

    Parameters
    ----------
    scenario : Scenario
    route_t : ndarray, shape (n,)
        Times of the route judged, s.
    route : ndarray, shape (n, 2)
        Its positions, m.
    obstacles : sequence of callables
        Predicted obstacle positions ``t (n,) -> (n, 2)``.
    margins : ndarray, shape (m,)
        The margins before inflation (with ``controller.margin_inflation``), m.
    spreads : sequence of Spread or None
        Their position uncertainty (None: no chance radius).
    """
    ctl = scenario.controller
    out = np.asarray(margins, dtype=float) + ctl.tracking_allowance
    if ctl.risk is None or spreads is None:
        return out
    for i, (obs, spread) in enumerate(zip(obstacles, spreads)):
        gap = np.hypot(*(route - np.asarray(obs(route_t))).T)
        # a plan is flown for one replan period: later stretches are replanned on newer data;
        # an obstacle seen once brings the early replan with its second frame
        flown = ctl.replan_period
        if ctl.early_replan and not np.isfinite(spread.accel):
            flown = min(flown, ctl.sample_period + scenario.robot.camera_latency)
        when = min(route_t[int(np.argmin(gap))], route_t[0] + flown)
        out[i] += float(chance_radius(spread(np.array([when])), ctl.risk)[0])
    return out


def recovery_margins(
    scenario: Scenario,
    t: float,
    start: FloatArray,
    target: Callable[[FloatArray], FloatArray],
    obstacles: Sequence[Callable[[FloatArray], FloatArray]],
    nominal: FloatArray,
    inflated: FloatArray,
    notes: list[Note],
) -> FloatArray:
    """The margins a replan may keep, shape (m,), m (see the module).

    The inflation gives way where the replan's own ends need it: a margin is at most
    the clearance of the (already safe, :func:`safe_terminal`) target end, but never
    below the nominal margin there; and at most the start's clearance. A start inside
    the nominal margin is a recovery (one note each, kind ``recovery``): the margin
    is the current clearance, so the plan gets no closer.

    Parameters
    ----------
    scenario : Scenario
    t : float
        Replan time, s.
    start : ndarray, shape (2,)
        The robot's position, m.
    target : callable
        The target prediction (its end safe).
    obstacles : sequence of callables
        Predicted obstacle positions.
    nominal, inflated : ndarray, shape (m,)
        The margins before and after :func:`planning_margins`, m.
    notes : list of Note
        Appended to.
    """
    t_int = scenario.mission.t_int
    end = np.asarray(target(np.array([t_int])))[0]
    out = np.array(inflated, dtype=float)
    for i, obs in enumerate(obstacles):
        o = scenario.obstacles[i]
        at_end = float(np.hypot(*(end - np.asarray(obs(np.array([t_int])))[0])))
        out[i] = max(min(out[i], at_end - RECOVERY_SLACK), min(nominal[i], out[i]))
        gap = float(np.hypot(*(np.asarray(start) - np.asarray(obs(np.array([t])))[0])))
        if gap - RECOVERY_SLACK >= out[i]:
            continue
        kept = max(gap - RECOVERY_SLACK, 0.0)
        if gap < nominal[i]:
            text = (
                f"the start is {gap:.3f} m from predicted {o.name!r}, inside its margin "
                f"{nominal[i]:.3f} m: this replan keeps at least {kept:.3f} m (no closer)"
            )
            data = {"name": o.name, "clearance": gap, "margin": float(nominal[i]), "kept": kept}
            notes.append(Note("recovery", text, data))
        out[i] = kept
    return out


def safe_terminal(
    scenario: Scenario,
    target: Callable[[FloatArray], FloatArray],
    obstacles: Sequence[Callable[[FloatArray], FloatArray]],
    margins: FloatArray,
    notes: list[Note],
) -> Callable[[FloatArray], FloatArray]:
    """The target prediction, its end moved to the nearest safe point when it lies inside
    a margin at T_int (see the module); unchanged otherwise."""
    t_int = scenario.mission.t_int
    when = np.array([t_int])
    end = np.asarray(target(when))[0]
    moved, hit = end.copy(), []
    for _ in range(3):  # pushing out of one margin may enter another
        clear = True
        for i, obs in enumerate(obstacles):
            o = np.asarray(obs(when))[0]
            away = moved - o
            dist = float(np.hypot(*away))
            if dist < margins[i] + 1e-3:
                unit = away / dist if dist > 1e-9 else np.array([1.0, 0.0])
                moved = o + (margins[i] + _END_SPARE) * unit
                hit.append(scenario.obstacles[i].name)
                clear = False
        if clear:
            break
    if not hit:
        return target
    shift = moved - end
    names = ", ".join(repr(n) for n in dict.fromkeys(hit))
    text = (
        f"the predicted target end is inside the margin of {names}: the plan ends at the "
        f"nearest safe point, {float(np.hypot(*shift)):.3f} m from it (no safe interception)"
    )
    notes.append(Note("adjust", text, {"names": list(dict.fromkeys(hit)), "end": moved.tolist()}))
    return _moved_end(target, shift, t_int)


def reachable_terminal(
    t: float,
    t_int: float,
    start: FloatArray,
    target: Callable[[FloatArray], FloatArray],
    max_speed: float,
    notes: list[Note],
) -> Callable[[FloatArray], FloatArray]:
    """The target prediction, its end pulled toward ``start`` onto the disk the robot can
    reach at :data:`REACH_SHARE` of ``max_speed`` (m/s) by ``t_int`` (s) when it lies beyond;
    unchanged otherwise.

    A replan whose end cannot be reached has no solution: rather than keep an older
    plan (which ends further off), the plan ends at the reachable point nearest the
    predicted end, and later replans on newer data may find the target within reach.
    """
    end = np.asarray(target(np.array([t_int])))[0]
    away = end - np.asarray(start, dtype=float)
    dist, reach = float(np.hypot(*away)), REACH_SHARE * max_speed * max(t_int - t, 0.0)
    if dist <= reach:
        return target
    moved = np.asarray(start, dtype=float) + away * (reach / dist)
    text = (
        f"the predicted target end is {dist:.3f} m away, beyond reach ({reach:.3f} m at "
        f"{REACH_SHARE:g} x {max_speed:.3g} m/s): the plan ends at the reachable point nearest "
        f"it, {dist - reach:.3f} m short"
    )
    notes.append(Note("adjust", text, {"end": moved.tolist(), "short": dist - reach}))
    return _moved_end(target, moved - end, t_int)


def _moved_end(
    target: Callable[[FloatArray], FloatArray], shift: FloatArray, t_int: float
) -> Callable[[FloatArray], FloatArray]:
    """``target`` with its end moved by ``shift`` (m), blended in over the last
    :data:`END_BLEND` s before ``t_int``."""

    def shifted(t: FloatArray) -> FloatArray:
        tq = np.asarray(t, dtype=float)
        blend = np.clip((np.atleast_1d(tq) - (t_int - END_BLEND)) / END_BLEND, 0.0, 1.0)
        out = np.asarray(target(np.atleast_1d(tq))) + blend[:, None] * shift
        return out[0] if tq.ndim == 0 else out

    return shifted
