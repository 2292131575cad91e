"""Planning settings over a mission: the schedule and the rule-based adaptation.

:func:`scheduled_settings` applies ``controller.schedule`` (time-triggered
changes of v_max and of the steering weights w_b). :func:`classify_encounter`
and :func:`adapt_settings` implement the rules of the paper's Sec. 5.2 on top
of it: each obstacle's predicted encounter with the pursuer's intended route
is classified, and the velocity barrier and that obstacle's steering weight
are adapted --

=============  =====================================================  =======================
encounter      meaning (obstacle velocity vs pursuer velocity)        rule
=============  =====================================================  =======================
clear          never within ``margin + NEAR`` in the look-ahead       unchanged
static         obstacle speed below ``STATIC_SPEED``                  steer: w_b x 1.5 (Ex. 1)
head-on        directions more than 135 deg apart                     slow down (v_max x 0.75)
                                                                      and steer (w_b x 1.5)
                                                                      (Ex. 2b, Ex. 3a)
crossing       otherwise, obstacle at least as fast as the pursuer    slow down (x 0.8) and
                                                                      steer (x 1.5) (Ex. 2a)
crossing       otherwise, slower obstacle                             steer: w_b x 1.5
overtaking     within 45 deg, obstacle slower                         speed up (v_max to the
                                                                      saturation speed) and
                                                                      steer (w_b x 2) (Ex. 3b
                                                                      configuration 3)
following      within 45 deg, obstacle as fast or faster              unchanged
=============  =====================================================  =======================

Slow-downs take precedence over speed-ups (the smallest slowed barrier
wins). Adaptation starts again from the scheduled settings at every replan,
so factors never compound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Union

import numpy as np

from ..scenario.config import Scenario

__all__ = [
    "Settings",
    "Encounter",
    "scheduled_settings",
    "classify_encounter",
    "adapt_settings",
    "STATIC_SPEED",
    "NEAR",
    "LOOKAHEAD",
]

#: Obstacles slower than this are static, m/s.
STATIC_SPEED = 0.05
#: An encounter matters when the predicted closest approach is below margin + NEAR, m.
NEAR = 0.5
#: How far ahead encounters are looked for, s.
LOOKAHEAD = 3.0

_RULES: dict[str, tuple[Union[float, Literal["max"]], float]] = {
    # kind: (v_max factor or 'max', w_b factor)
    "clear": (1.0, 1.0),
    "static": (1.0, 1.5),
    "head-on": (0.75, 1.5),
    "crossing-fast": (0.8, 1.5),
    "crossing": (1.0, 1.5),
    "overtaking": ("max", 2.0),
    "following": (1.0, 1.0),
}


@dataclass(frozen=True)
class Settings:
    """The velocity barrier ``v_max`` (m/s) and steering weights ``w_b`` (m,) of one replan."""

    v_max: float
    w_b: np.ndarray


@dataclass(frozen=True)
class Encounter:
    """A predicted encounter of the pursuer's route with one obstacle.

    Attributes
    ----------
    name, kind : str
        Obstacle name; one of the encounters of the module table (``crossing``
        covers both crossing rules; see ``fast``).
    t_closest : float
        Time of the predicted closest approach, s.
    distance : float
        Predicted centre distance then, m.
    obstacle_speed, pursuer_speed : float
        Speeds then, m/s.
    angle_deg : float
        Angle between the two velocities, degrees (nan when either is ~0).
    """

    name: str
    kind: str
    t_closest: float
    distance: float
    obstacle_speed: float
    pursuer_speed: float
    angle_deg: float

    @property
    def fast(self) -> bool:
        """The obstacle is at least as fast as the pursuer."""
        return self.obstacle_speed >= self.pursuer_speed


def scheduled_settings(scenario: Scenario, t: float) -> Settings:
    """v_max and w_b at time ``t``: the scenario's values after every schedule entry with
    ``entry.t <= t`` (later entries override earlier ones, key by key)."""
    v_max = scenario.pursuer.v_max
    names = [o.name for o in scenario.obstacles]
    w_b = np.array([o.w_b for o in scenario.obstacles], dtype=float)
    for entry in scenario.controller.schedule:
        if entry.t > t + 1e-9:
            break
        v_max = entry.v_max if entry.v_max is not None else v_max
        for name, value in entry.w_b:
            if name in names:  # not when out of the plan (region of interest)
                w_b[names.index(name)] = value
    return Settings(v_max=float(v_max), w_b=w_b)


def classify_encounter(name: str, t, route, route_velocity, obstacle, margin: float) -> Encounter:
    """Classify the encounter of a route with an obstacle's predicted motion.

    Parameters
    ----------
    name : str
    t : ndarray, shape (n,)
        Times of the route samples (the look-ahead window), s.
    route : ndarray, shape (n, 2)
        The pursuer's intended positions, m.
    route_velocity : ndarray, shape (n, 2)
        Its velocities, m/s.
    obstacle : Prediction or callable
        ``t (n,) -> (n, 2)`` predicted obstacle positions.
    margin : float
        d_i, m.

    Returns
    -------
    Encounter
    """
    t = np.asarray(t, dtype=float)
    p_obs = np.asarray(obstacle(t))
    dist = np.hypot(*(route - p_obs).T)
    j = int(np.argmin(dist))
    dt = max(1e-3, 0.01 * (t[-1] - t[0]))
    tj = np.array([t[j]])
    v_obs = (np.asarray(obstacle(tj + dt)) - np.asarray(obstacle(tj)))[0] / dt
    v_p = np.asarray(route_velocity)[j]
    so, sp = float(np.hypot(*v_obs)), float(np.hypot(*v_p))
    angle = (
        math.degrees(math.acos(np.clip(np.dot(v_obs, v_p) / (so * sp), -1, 1)))
        if so > 1e-9 and sp > 1e-9
        else float("nan")
    )
    if dist[j] > margin + NEAR:
        kind = "clear"
    elif so < STATIC_SPEED:
        kind = "static"
    elif not math.isnan(angle) and angle > 135.0:
        kind = "head-on"
    elif not math.isnan(angle) and angle < 45.0:
        kind = "overtaking" if so < sp else "following"
    else:
        kind = "crossing"
    return Encounter(name, kind, float(t[j]), float(dist[j]), so, sp, angle)


def adapt_settings(base: Settings, encounters, max_speed: float) -> tuple[Settings, list[str]]:
    """Apply the rules of the module table to ``base``.

    Parameters
    ----------
    base : Settings
        The scheduled settings.
    encounters : sequence of Encounter
        One per obstacle, in the scenario's obstacle order.
    max_speed : float
        The robot's saturation speed (the ``overtaking`` barrier), m/s.

    Returns
    -------
    settings : Settings
    decisions : list of str
        One line per obstacle that is not ``clear``.
    """
    w_b = base.w_b.copy()
    slow, fast = [], []
    decisions = []
    for i, enc in enumerate(encounters):
        rule = "crossing-fast" if enc.kind == "crossing" and enc.fast else enc.kind
        v_factor, w_factor = _RULES[rule]
        w_b[i] = base.w_b[i] * w_factor
        if v_factor == "max":
            fast.append(max_speed)
        elif v_factor != 1.0:
            slow.append(base.v_max * v_factor)
        if enc.kind != "clear":
            decisions.append(
                f"{enc.name}: {rule} (obstacle {enc.obstacle_speed:.2f} m/s, pursuer "
                f"{enc.pursuer_speed:.2f} m/s, angle {enc.angle_deg:.0f} deg, closest "
                f"{enc.distance:.2f} m at t={enc.t_closest:.2f} s) -> w_b {w_b[i]:.3g}"
            )
    v_max = min(slow) if slow else max(fast) if fast else base.v_max
    v_max = min(v_max, max_speed)
    if decisions:
        decisions.append(f"v_max {base.v_max:.3g} -> {v_max:.3g} m/s")
    return Settings(v_max=float(v_max), w_b=w_b), decisions
