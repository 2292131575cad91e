"""Hard closed-loop missions: the distribution of the closed-loop safety benchmark.

:func:`hard_mission` draws a mission from the ranges below, screens it and
redraws, from the same seed's :class:`numpy.random.Generator`, until the screen
passes; so a seed always gives the same mission. Missions are built as dicts
and go through :func:`~pursuit_ocp.scenario.loader.scenario_from_dict`.

The distribution (one draw, :func:`draw_hard_mission`):

* ``T_int`` uniform in [5, 11] s; ``v_max`` in [1.0, 1.8] m/s; the default robot
  (300 deg/s turn rate) and the default pursuer (radius 0.2 m), its heading
  uniform in [0, 360) deg; weights ``w_d = 0.2``, ``w_v = 1``, ``w_b = 0.8``.
* The target starts uniformly in [-1, 1]^2 and moves at 0.1-0.45 m/s, heading
  uniform: on a line, or (probability 1/2) on an arc turning at a rate uniform in
  [-25, 25] deg/s. The pursuer starts 3-6 m from the target's start, in a
  uniform direction.
* 1-4 obstacles (uniform), each of radius 0.1 m and margin uniform in
  [0.25, 0.5] m. The straight route runs from the pursuer's start to the target's
  position at ``T_int``; each obstacle crosses it at a fraction ``s`` uniform in
  [0.2, 0.8]: it is at the route point ``s`` (plus an offset uniform in
  [-0.2, 0.2] m per axis) at ``s T_int``. Speed uniform in [0.2, 1.2] m/s,
  heading uniform. Its motion is one of :data:`MOTIONS`: ``static`` (1/6),
  ``linear`` (2/6), ``accelerating`` (1/6: along its heading at a rate uniform in
  [-0.08, 0.15] m/s^2, coming to rest, not reversing, when it decelerates to 0),
  ``arc`` (1/6: turning at a rate uniform in [-30, 30] deg/s) and ``stop-and-go``
  (1/6: waypoints; it reaches the route point at ``s T_int``, halts there for
  0.5-2 s, then moves on along its heading at its speed).
* ``controller.mode: shrinking`` (the default controller otherwise); in a third
  of the missions (probability 1/3) a noisier camera, ``robot.camera_std``
  uniform in [0.02, 0.05] m (else the default 0.01 m); ``robot.seed`` drawn.
* Default solver settings.

The screen (:func:`screen_failure`): the pursuer's start, and the target over
the last second before ``T_int``, are clear of every margin by 30 %
(distance >= 1.3 margin); the robot, with its turn rate and acceleration, can keep
out of every margin from its start (:func:`~pursuit_ocp.testing.escape.start_escape`:
some manoeuvre of a grid keeps a clearance >= 0 over the first second, true laws);
and the ground-truth open-loop plan (:func:`pursuit_ocp.plan`) intercepts with at
least 5 cm to spare on every margin. The open-loop plan may turn in place at once,
the robot may not: without the escape screen a start that faces away from an
obstacle closing on it passes and is lost by any planner (seed 20's first draw,
-0.035 m; the only one in seeds 0-599, screened out since 2026-12-24).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from ..errors import ScenarioError
from ..evaluation.metrics import compute_metrics
from ..planning.plan import plan
from ..scenario.config import Scenario
from ..scenario.laws import MOTION
from ..scenario.loader import scenario_from_dict
from .escape import start_escape

__all__ = [
    "MOTIONS",
    "HardDraw",
    "draw_hard_mission",
    "clearances",
    "screen_failure",
    "hard_mission_dict",
    "hard_mission",
]

#: The obstacle motion classes, in the order of their shares 1/6, 2/6, 1/6, 1/6, 1/6.
MOTIONS = ("static", "linear", "accelerating", "arc", "stop-and-go")
#: One die face per sixth: ``linear`` has two.
_FACES = ("static", "linear", "linear", "accelerating", "arc", "stop-and-go")
#: Screen: start and target end clear of every margin by this factor.
CLEAR_FACTOR = 1.3
#: Screen: the open-loop plan's least clearance over every margin, m.
PLAN_SPARE = 0.05


@dataclass(frozen=True)
class HardDraw:
    """One draw of :func:`draw_hard_mission`, before the screen.

    Attributes
    ----------
    scenario : dict
        The scenario as plain data (for :func:`~pursuit_ocp.scenario_from_dict`).
    motions : tuple of str
        Each obstacle's motion class, one of :data:`MOTIONS`.
    noisy : bool
        Whether the noisier camera (``camera_std`` in [0.02, 0.05] m) was drawn.
    """

    scenario: dict[str, Any]
    motions: tuple[str, ...]
    noisy: bool


def _target(rng: np.random.Generator) -> dict[str, Any]:
    """The target's law: 0.1-0.45 m/s on a line, or (1/2) an arc of up to +-25 deg/s."""
    start = rng.uniform(-1, 1, 2).tolist()
    speed = float(rng.uniform(0.1, 0.45))
    heading = float(rng.uniform(0, 360))
    if rng.random() < 0.5:
        return {"type": "linear", "start": start, "speed": speed, "heading_deg": heading}
    turn = float(rng.uniform(-25, 25))
    return {
        "type": "arc",
        "start": start,
        "speed": speed,
        "heading_deg": heading,
        "turn_rate_deg": turn,
    }


def _shifted(law: dict[str, Any], near: np.ndarray, t_near: float) -> dict[str, Any]:
    """``law`` (its start at the origin) with the start moved so it is at ``near`` at ``t_near``."""
    at = MOTION({**law, "start": [0.0, 0.0]}, "probe").position(t_near)
    return {**law, "start": (near - at).tolist()}


def _obstacle_law(
    rng: np.random.Generator, kind: str, near: np.ndarray, t_near: float, T: float
) -> dict[str, Any]:
    """A law of class ``kind`` at ``near`` at time ``t_near`` (see the module docstring)."""
    speed = float(rng.uniform(0.2, 1.2))
    heading = float(rng.uniform(0, 360))
    line = {"type": "linear", "speed": speed, "heading_deg": heading}
    if kind == "static":
        return {"type": "static", "position": near.tolist()}
    if kind == "linear":
        return _shifted(line, near, t_near)
    if kind == "accelerating":
        acc = float(rng.uniform(-0.08, 0.15))
        law = {**line, "acceleration": acc}
        if acc < 0 and speed / -acc < T + 10:  # decelerates to rest, then stays
            law = {
                "type": "phases",
                "segments": [
                    {"duration": speed / -acc, "motion": law},
                    {"duration": T + 10, "motion": {"type": "static"}},
                ],
            }
        return _shifted(law, near, t_near)
    if kind == "arc":
        turn = float(rng.uniform(-30, 30))
        return _shifted({**line, "type": "arc", "turn_rate_deg": turn}, near, t_near)
    hold = float(rng.uniform(0.5, 2.0))
    u = np.array([np.cos(np.radians(heading)), np.sin(np.radians(heading))])
    far = T + 10.0
    points = [
        [0.0, *(near - speed * t_near * u)],
        [t_near, *near],
        [t_near + hold, *near],
        [t_near + hold + far, *(near + speed * far * u)],
    ]
    return {"type": "waypoints", "points": [[float(c) for c in p] for p in points]}


def draw_hard_mission(rng: np.random.Generator, name: str = "hard-mission") -> HardDraw:
    """One mission drawn from the hard distribution, without the screen (no solve).

    The ranges are the module docstring's: ``T_int`` 5-11 s, ``v_max`` 1.0-1.8 m/s,
    a start 3-6 m from the target's start, a target at 0.1-0.45 m/s on a line or
    (1/2) an arc of up to +-25 deg/s, 1-4 obstacles crossing the straight route at
    20-80 % of the horizon (+-0.2 m) at 0.2-1.2 m/s with margins 0.25-0.5 m,
    classes static 1/6, linear 2/6, accelerating (-0.08 to 0.15 m/s^2) 1/6, arc
    (+-30 deg/s) 1/6, stop-and-go (halts 0.5-2 s) 1/6, and a noisier camera
    (0.02-0.05 m) in 1/3 of the missions.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness.
    name : str
        The scenario's name.

    Returns
    -------
    HardDraw
    """
    T = float(rng.uniform(5, 11))
    v_max = float(rng.uniform(1.0, 1.8))
    target = _target(rng)
    a = rng.uniform(0, 2 * np.pi)
    start = np.asarray(target["start"]) + rng.uniform(3, 6) * np.array([np.cos(a), np.sin(a)])
    end = MOTION(target, "target").position(T)
    obstacles, motions = [], []
    for i in range(int(rng.integers(1, 5))):
        kind = _FACES[int(rng.integers(0, 6))]
        s = float(rng.uniform(0.2, 0.8))
        near = start + s * (end - start) + rng.uniform(-0.2, 0.2, 2)
        margin = float(rng.uniform(0.25, 0.5))
        law = _obstacle_law(rng, kind, near, s * T, T)
        obstacles.append({"name": f"obs{i}", "radius": 0.1, "margin": margin, "motion": law})
        motions.append(kind)
    noisy = bool(rng.random() < 1 / 3)
    robot: dict[str, Any] = {"seed": int(rng.integers(0, 2**31))}
    if noisy:
        robot["camera_std"] = float(rng.uniform(0.02, 0.05))
    scenario = {
        "name": name,
        "mission": {"t_int": T},
        "pursuer": {
            "start": start.tolist(),
            "v_max": v_max,
            "heading_deg": float(rng.uniform(0, 360)),
        },
        "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.8},
        "target": {"radius": 0.1, "motion": target},
        "obstacles": obstacles,
        "controller": {"mode": "shrinking"},
        "robot": robot,
    }
    return HardDraw(scenario, tuple(motions), noisy)


def clearances(scenario: Scenario) -> tuple[float, float]:
    """Least ``distance / margin`` of the pursuer's start, and of the target over the last second.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    (float, float)
        Over every obstacle, against its true law: at t = 0 from the start, and
        over [T_int - 1, T_int] from the target (1 = on the margin).
    """
    T = scenario.mission.t_int
    tt = np.linspace(max(T - 1.0, 0.0), T, 101)
    p_tar = scenario.target.motion.position(tt)
    start = np.asarray(scenario.pursuer.start)
    at_start, at_end = np.inf, np.inf
    for o in scenario.obstacles:
        at_start = min(at_start, float(np.hypot(*(start - o.motion.position(0.0)))) / o.margin)
        gap = np.hypot(*(p_tar - o.motion.position(tt)).T)
        at_end = min(at_end, float(np.min(gap)) / o.margin)
    return at_start, at_end


def screen_failure(scenario: Scenario) -> Optional[str]:
    """Why a mission fails the screen (the module docstring's), None when it passes.

    Parameters
    ----------
    scenario : Scenario
        Its open-loop plan (:func:`pursuit_ocp.plan`, true laws) is solved only
        when the start and target-end clearances and the start's escape pass.

    Returns
    -------
    str or None
    """
    at_start, at_end = clearances(scenario)
    if at_start < CLEAR_FACTOR:
        return f"start at {at_start:.2f} margins"
    if at_end < CLEAR_FACTOR:
        return f"target end at {at_end:.2f} margins"
    escape, _ = start_escape(scenario)
    if escape < 0.0:
        return f"no escape from the start keeps the margins ({escape:.3f} m)"
    open_loop = dataclasses.replace(
        scenario, controller=dataclasses.replace(scenario.controller, mode="open-loop")
    )
    result = plan(open_loop)
    if not result.success or result.trajectory is None:
        return f"open-loop plan failed: {result.status}"
    m = compute_metrics(result.trajectory, open_loop)
    spare = min(m.msm[o.name] - o.margin for o in scenario.obstacles)
    if spare < PLAN_SPARE:
        return f"open-loop plan spares {spare:.3f} m"
    if not m.intercepted:
        return f"open-loop plan misses by {m.final_miss:.3f} m"
    return None


def hard_mission_dict(seed: int, max_draws: int = 1000) -> dict[str, Any]:
    """The plain data of :func:`hard_mission` (``seed``'s first draw that passes the screen).

    Parameters
    ----------
    seed : int
        Seeds ``numpy.random.default_rng``; every redraw comes from that generator.
    max_draws : int
        Give up after this many draws.

    Returns
    -------
    dict
        For :func:`~pursuit_ocp.scenario_from_dict`; named ``hard-<seed>``.

    Raises
    ------
    RuntimeError
        When no draw passes within ``max_draws``.
    """
    rng = np.random.default_rng(seed)
    for _ in range(max_draws):
        data = draw_hard_mission(rng, name=f"hard-{seed}").scenario
        try:
            scenario = scenario_from_dict(data)
        except ScenarioError:
            continue
        if screen_failure(scenario) is None:
            return data
    raise RuntimeError(f"seed {seed}: no draw passed the screen in {max_draws} draws")


def hard_mission(seed: int) -> Scenario:
    """A hard closed-loop mission (the module docstring's distribution and screen).

    ``T_int`` 5-11 s; start 3-6 m from the target's start; target 0.1-0.45 m/s on
    a line or (1/2) an arc of up to +-25 deg/s; 1-4 obstacles crossing the
    straight route at 20-80 % of the horizon (+-0.2 m), 0.2-1.2 m/s, margins
    0.25-0.5 m, static 1/6, linear 2/6, accelerating 1/6, arc 1/6, stop-and-go
    1/6; ``v_max`` 1.0-1.8 m/s; a noisier camera (0.02-0.05 m) in 1/3;
    ``controller.mode: shrinking``; screened, redrawn until the screen passes.

    Parameters
    ----------
    seed : int

    Returns
    -------
    Scenario
    """
    return scenario_from_dict(hard_mission_dict(seed))
