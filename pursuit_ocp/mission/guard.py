"""The safety layer in the loop: every tracked command checked, every intervention logged.

:class:`SafeCommands` feeds the :class:`~pursuit_ocp.mission.safety.SafetyLayer` the
mission's latest predictions and uncertainty (:class:`~pursuit_ocp.mission.foresight.Foresight`),
the obstacles the plan accounts for, the pose estimate and a speed estimate (the
applied speeds through the acceleration limit), and logs each intervention once
when it starts and once when it ends (kind ``intervention``). A robot that tracks
plans itself (a link: UDP, ROS 2) does not take commands: there each intervention
is sent as the escape plan the layer vouched for (``on_escape``, the loop's
``on_plan``), and the tracker follows it until the next replan.

Units: s, m, m/s, rad/s.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from ..model.solution import Trajectory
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
    on_escape : callable, optional
        ``on_escape(plan, speed_cap)``: sends an escape plan to a robot with
        ``tracks_plans`` (ignored for the others).

    Attributes
    ----------
    interventions : int
        How many interventions started.
    steps : int
        Control steps with an intervention.
    escapes : int
        Escape plans sent (robots that track plans).
    """

    def __init__(
        self,
        scenario: Scenario,
        robot: Robot,
        foresight: Foresight,
        sensing: RegionFilter,
        history: MeasurementHistory,
        note: Callable[[float, Note], None],
        on_escape: Optional[Callable[[Trajectory, float], None]] = None,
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
            halts=ctl.halt_hypothesis,
        )
        self._speed = 0.0
        self._since: Optional[float] = None
        self._sent: Optional[tuple[float, float]] = None
        self.on_escape = on_escape if robot.tracks_plans else None
        self.interventions = self.steps = self.escapes = 0

    def __call__(self, t: float, wanted: tuple[float, float], dt: float) -> tuple[float, float]:
        """The command to apply at ``t`` s instead of ``wanted`` (``(v, omega)``)."""
        sc = self.sc
        names = [o.name for o in sc.obstacles]
        active = self.sensing.in_plan(self.history, names, t)
        used = [o for o in sc.obstacles if active is None or o.name in active]
        _, obstacles = self.foresight.predictions(only=active)
        verdict = self.layer.check(
            t,
            (*self.robot.pose(), self._speed),  # checked and escaped from the same state
            wanted,
            obstacles,
            [o.margin + sc.controller.margin_inflation for o in used],
            self.foresight.spreads(only=active),
            [o.name for o in used],
            [self.history.last_position("obstacle", o.name) for o in used],
        )
        state = (*self.robot.pose(), self._speed)
        sent = self._send(t, state, verdict)
        self._log(t, wanted, verdict, sent)
        step = sc.robot.max_acceleration * dt
        self._speed += float(np.clip(verdict.command[0] - self._speed, -step, step))
        return verdict.command

    def _send(self, t: float, state: tuple, verdict: Verdict) -> bool:
        """Over a link the robot tracks plans, not commands: an intervention reaches it as the
        escape plan (:meth:`~pursuit_ocp.mission.safety.SafetyLayer.escape`), sent when it
        starts and whenever the chosen command changes; True if one was sent now."""
        if self.on_escape is None or not verdict.intervened:
            self._sent = None
            return False
        if self._sent == verdict.command:
            return False
        plan = self.layer.escape(t, state, verdict, self.sc.mission.t_int)
        self.on_escape(plan, self.robot.max_speed)
        self._sent, self.escapes = verdict.command, self.escapes + 1
        return True

    def _log(self, t: float, wanted: tuple[float, float], verdict: Verdict, sent: bool) -> None:
        if verdict.intervened:
            self.steps += 1
        if verdict.intervened and self._since is None:
            self._since, self.interventions = t, self.interventions + 1
            v, w = verdict.command
            text = (
                f"safety layer: command ({wanted[0]:.2f} m/s, {wanted[1]:.2f} rad/s) -> "
                f"({v:.2f} m/s, {w:.2f} rad/s): it would bring the robot inside the margin "
                f"of {verdict.obstacle!r} (clearance now {verdict.clearance:+.3f} m)"
                + ("; the escape plan sent to the robot" if sent else "")
            )
            data = {
                "phase": "start",
                "name": verdict.obstacle,
                "clearance": verdict.clearance,
                "wanted": list(wanted),
                "applied": [v, w],
                "sent_plan": sent,
                "backup": self.layer.backup_command(verdict.backup),
            }
            self.note(t, Note("intervention", text, data))
        elif not verdict.intervened and self._since is not None:
            took = t - self._since
            text = f"safety layer: tracked command safe again after {took:.2f} s"
            self.note(t, Note("intervention", text, {"phase": "end", "duration": took}))
            self._since = None
