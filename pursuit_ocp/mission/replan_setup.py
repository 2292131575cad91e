"""The problem of one replan, from the robot's position to the predicted target at T_int.

* :func:`replan_problem` -- pure: the :class:`~pursuit_ocp.model.problem.ProblemData`
  of a replan, with its adjustments (the barrier capped at the saturation speed
  and raised when the predicted target end is far; with ``controller.recovery``
  the margins and the end of :mod:`~pursuit_ocp.mission.recovery`; with
  ``controller.adaptive_rules`` the encounter rules of
  :mod:`~pursuit_ocp.mission.rules`) returned as log notes. No margin is ever
  shrunk to make a replan feasible.

:mod:`~pursuit_ocp.mission.replan` (the replan policy) re-exports it.

Units: s, m, m/s.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from ..model.problem import ProblemData, turn_limit_of
from ..model.solution import Trajectory
from ..scenario.config import Scenario
from .events import Note
from .intent import Prediction
from .recovery import planning_margins, reachable_terminal, recovery_margins, safe_terminal
from .uncertainty import Spread
from .rules import LOOKAHEAD, Settings, adapt_settings, classify_encounter, scheduled_settings

__all__ = ["replan_problem", "relieved_speed"]


def replan_problem(
    scenario: Scenario,
    t: float,
    start: np.ndarray,
    target: Prediction,
    obstacles: tuple,
    *,
    max_speed: float,
    current: Optional[Trajectory] = None,
    spreads: Optional[Sequence[Spread]] = None,
    velocity: Optional[np.ndarray] = None,
    unadopted: int = 0,
) -> tuple[ProblemData, list[Note]]:
    """The problem of a replan at ``t`` from ``start`` to the predicted target at T_int.

    Parameters
    ----------
    scenario : Scenario
        Weights, margins, schedule and controller settings.
    t : float
        Replan time, s.
    start : ndarray, shape (2,)
        The robot's position estimate, m.
    target : Prediction
    obstacles : tuple of Prediction
        In scenario order.
    max_speed : float
        The robot's saturation speed, m/s.
    current : Trajectory, optional
        The plan in force (the route the encounter rules and the margins' inflation
        judge); without one a straight constant-speed route to the predicted target
        end is judged.
    spreads : sequence of Spread, optional
        The obstacles' position uncertainty (with ``controller.risk``, each margin
        grows by its chance radius at the route's closest approach).
    velocity : ndarray, shape (2,), optional
        The robot's velocity vector now, m/s (the last commanded speed along the
        estimated heading): the plan's first interval is limited against it when
        ``solver.turn_rate`` is on (``auto`` is, in closed loop).
    unadopted : int, optional
        Replans in a row before this one that adopted no plan: with
        ``controller.speed_relief`` each raises ``v_max`` halfway to the saturation
        speed (:func:`relieved_speed`).

    Returns
    -------
    data : ProblemData
    notes : list of Note
        The adjustments made, in order (kinds ``rules`` and ``adjust``).
    """
    t_int = scenario.mission.t_int
    ctl = scenario.controller
    notes: list[Note] = []
    settings = scheduled_settings(scenario, t)
    margins = np.array([o.margin for o in scenario.obstacles]) + ctl.margin_inflation
    if ctl.adaptive_rules and scenario.obstacles:
        settings = _adapted(
            scenario, t, start, target, obstacles, settings, margins, max_speed, current, notes
        )
    if ctl.recovery:
        target = reachable_terminal(t, t_int, start, target, max_speed, notes)  # type: ignore[assignment]
        target = safe_terminal(scenario, target, obstacles, margins, notes)  # type: ignore[assignment]
    route_t, route = _route(t, t_int, start, target, current)
    inflated = planning_margins(scenario, route_t, route, obstacles, margins, spreads)
    if ctl.recovery:
        margins = recovery_margins(scenario, t, start, target, obstacles, margins, inflated, notes)
    else:  # no recovery: the inflated margins as they are, even if the start violates one
        margins = inflated
    end = np.asarray(target(np.array([t_int])))[0]
    v_max = _speed_limit(settings.v_max, start, end, t_int - t, max_speed, notes)
    if ctl.speed_relief:
        v_max = relieved_speed(v_max, max_speed, unadopted, notes)
    data = ProblemData(
        start=np.asarray(start, dtype=float),
        t0=float(t),
        t_final=float(t_int),
        target=target,
        obstacles=obstacles,
        margins=margins,
        w_b=settings.w_b,
        w_d=float(scenario.weights.w_d),
        w_v=float(scenario.weights.w_v),
        v_max=float(v_max),
        names=tuple(o.name for o in scenario.obstacles),
        turn=turn_limit_of(scenario, closed_loop=True),
        start_velocity=None if velocity is None else np.asarray(velocity, dtype=float),
    )
    return data, notes


def relieved_speed(v_max: float, max_speed: float, unadopted: int, notes: list) -> float:
    """The speed barrier after ``unadopted`` replans in a row adopted no plan, m/s:
    ``v_max + (0.999 max_speed - v_max)(1 - 2^-unadopted)``, halfway to the saturation
    speed ``max_speed`` (m/s) per such replan (``v_max`` itself at or above it).

    Why: the barrier's ``v_max`` is a preference of the cost, the saturation speed the
    robot's limit. A problem whose detour needs nearly ``v_max`` all the way (the target
    end near the straight-line reach) is close to infeasible: the solvers then stall or
    prove it infeasible (hard missions 117, 149, 177: no plan for 1.6-4 s, missed) while
    the robot flies a plan made for older predictions. Relaxing the speed, never the
    margins, keeps safety before interception. A ``notes`` entry (kind ``adjust``) says so.
    """
    top = 0.999 * max_speed
    if unadopted <= 0 or v_max >= top:
        return v_max
    relieved = v_max + (top - v_max) * (1.0 - 0.5**unadopted)
    notes.append(
        Note(
            "adjust",
            f"{unadopted} replan(s) in a row adopted no plan: v_max {v_max:.3g} -> "
            f"{relieved:.3g} m/s (halfway to the saturation speed {max_speed:.3g} m/s each)",
        )
    )
    return relieved


def _route(t, t_int, start, target, current) -> tuple[np.ndarray, np.ndarray]:
    """Times (n,) and positions (n, 2) of the route judged: the plan in force, else a
    straight constant-speed route to the predicted target end."""
    tt = np.linspace(t, t_int, 41)
    if current is not None and current.t[0] <= t + 1e-9 and current.t[-1] >= t_int - 1e-9:
        s = current.sample(tt)
        return tt, np.column_stack([s["x"], s["y"]])
    end = np.asarray(target(np.array([t_int])))[0]
    tau = (tt - t) / max(t_int - t, 1e-9)
    return tt, start + np.outer(tau, end - start)


def _adapted(
    scenario, t, start, target, obstacles, settings: Settings, margins, max_speed, current, notes
) -> Settings:
    """The settings after the encounter rules, judged on the route over the lookahead."""
    t_int = scenario.mission.t_int
    tt = np.linspace(t, min(t_int, t + LOOKAHEAD), 61)
    if current is not None:
        s = current.sample(tt)
        route = np.column_stack([s["x"], s["y"]])
        vel = np.column_stack([s["v"] * np.cos(s["theta"]), s["v"] * np.sin(s["theta"])])
    else:  # straight constant-speed route to the target end
        end = np.asarray(target(np.array([t_int])))[0]
        u = (end - start) / (t_int - t)
        route = start + np.outer(tt - t, u)
        vel = np.tile(u, (tt.size, 1))
    encounters = [
        classify_encounter(o.name, tt, route, vel, obs, margins[i])
        for i, (o, obs) in enumerate(zip(scenario.obstacles, obstacles))
    ]
    adapted, decisions = adapt_settings(settings, encounters, max_speed)
    notes.extend(Note("rules", "rules: " + line) for line in decisions)
    return adapted


def _speed_limit(v_max: float, start, end, horizon: float, max_speed: float, notes) -> float:
    """The barrier capped at the saturation speed, raised (up to it) when the end is far."""
    if v_max > max_speed:
        notes.append(
            Note("adjust", f"v_max {v_max:.3g} capped at the saturation speed {max_speed:.3g} m/s")
        )
        v_max = max_speed
    need = float(np.hypot(*(end - start))) / horizon
    if need >= 0.95 * v_max:
        raised = min(max_speed * 0.999, need / 0.9)
        notes.append(
            Note(
                "adjust",
                f"predicted target end needs {need:.3g} m/s: v_max {v_max:.3g} -> "
                f"{max(raised, v_max):.3g} m/s",
            )
        )
        v_max = max(raised, v_max)
    return v_max
