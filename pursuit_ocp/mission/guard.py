"""The safety layer in the loop: every tracked command checked, every intervention logged.

:class:`SafeCommands` feeds the :class:`~pursuit_ocp.mission.safety.SafetyLayer` the
mission's latest predictions and uncertainty (:class:`~pursuit_ocp.mission.foresight.Foresight`),
the obstacles the plan accounts for, the pose estimate and a speed estimate (the
applied speeds through the acceleration limit), and logs each intervention once
when it starts and once when it ends (kind ``intervention``).

Units: s, m, m/s, rad/s.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from ..scenario.config import Scenario
from .events import Note
from .foresight import Foresight
from .history import MeasurementHistory
from .robot import Robot
from .safety import SafetyLayer, Verdict
from .sensing import RegionFilter

__all__ = ["SafeCommands"]


class SafeCommands:
    """The safety layer of one mission (see the module).

    Parameters
    ----------
    scenario : Scenario
    robot : Robot
    foresight : Foresight
    sensing : RegionFilter
        Which obstacles the plan accounts for.
    history : MeasurementHistory
    note : callable
        ``note(t, Note)``, the mission log.

    Attributes
    ----------
    interventions : int
        How many interventions started.
    steps : int
        Control steps with an intervention.
    """

    def __init__(
        self,
        scenario: Scenario,
        robot: Robot,
        foresight: Foresight,
        sensing: RegionFilter,
        history: MeasurementHistory,
        note: Callable[[float, Note], None],
    ):
        ctl = scenario.controller
        self.sc, self.robot, self.note = scenario, robot, note
        self.foresight, self.sensing, self.history = foresight, sensing, history
        self.layer = SafetyLayer(
            robot.max_speed,
            robot.max_turn_rate,
            scenario.robot.max_acceleration,
            ctl.safety_lookahead,
            ctl.risk,
        )
        self._speed = 0.0
        self._since: Optional[float] = None
        self.interventions = self.steps = 0

    def __call__(self, t: float, wanted: tuple[float, float], dt: float) -> tuple[float, float]:
        """The command to apply at ``t`` s instead of ``wanted`` (``(v, omega)``)."""
        sc = self.sc
        names = [o.name for o in sc.obstacles]
        active = self.sensing.in_plan(self.history, names, t)
        used = [o for o in sc.obstacles if active is None or o.name in active]
        _, obstacles = self.foresight.predictions(only=active)
        verdict = self.layer.check(
            t,
            (*self.robot.pose(), self._speed),
            wanted,
            obstacles,
            [o.margin + sc.controller.margin_inflation for o in used],
            self.foresight.spreads(only=active),
            [o.name for o in used],
        )
        self._log(t, wanted, verdict)
        step = sc.robot.max_acceleration * dt
        self._speed += float(np.clip(verdict.command[0] - self._speed, -step, step))
        return verdict.command

    def _log(self, t: float, wanted: tuple[float, float], verdict: Verdict) -> None:
        if verdict.intervened:
            self.steps += 1
        if verdict.intervened and self._since is None:
            self._since, self.interventions = t, self.interventions + 1
            v, w = verdict.command
            text = (
                f"safety layer: command ({wanted[0]:.2f} m/s, {wanted[1]:.2f} rad/s) -> "
                f"({v:.2f} m/s, {w:.2f} rad/s): it would bring the robot inside the margin "
                f"of {verdict.obstacle!r} (clearance now {verdict.clearance:+.3f} m)"
            )
            data = {
                "phase": "start",
                "name": verdict.obstacle,
                "clearance": verdict.clearance,
                "wanted": list(wanted),
                "applied": [v, w],
            }
            self.note(t, Note("intervention", text, data))
        elif not verdict.intervened and self._since is not None:
            took = t - self._since
            text = f"safety layer: tracked command safe again after {took:.2f} s"
            self.note(t, Note("intervention", text, {"phase": "end", "duration": took}))
            self._since = None
