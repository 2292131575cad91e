"""Client side of the UDP robot bridge: a scenario flown closed loop against a robot server.

:func:`fly_mission` is the whole flight: it connects a
:class:`~pursuit_ocp.bridge.udp_robot.UdpRobot` (the remote robot behind the
Robot interface), runs the shrinking-horizon loop of
:func:`~pursuit_ocp.mission.loop.run_mission` on it in real time, handing
every plan in force to the robot, and stops the robot at the end. Nothing
here prints; progress goes to a callback. Units: s, m, rad, m/s.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable, Optional

from ..mission.loop import MissionResult, run_mission
from ..planning.plan import Planner, default_planner
from ..scenario.config import Scenario
from .udp_robot import LinkStatus, UdpRobot

__all__ = ["FlightResult", "fly_mission", "parse_robot_url"]


def parse_robot_url(url: str) -> tuple[str, int]:
    """``udp://HOST:PORT`` -> ``(host, port)``; ValueError with a one-line reason."""
    m = re.fullmatch(r"udp://(\[[^\]]+\]|[^:/\[\]]+):(\d{1,5})", str(url))
    if not m or not 0 < int(m.group(2)) < 65536:
        raise ValueError(
            f"expected --robot udp://HOST:PORT (e.g. udp://127.0.0.1:47800), got {url!r}"
        )
    return m.group(1).strip("[]"), int(m.group(2))


@dataclass(frozen=True)
class FlightResult:
    """A mission flown over the link: the :class:`MissionResult`, the final
    :class:`LinkStatus` and the link's events (``t=... text`` lines)."""

    mission: MissionResult
    link: LinkStatus
    events: tuple


def fly_mission(
    scenario: Scenario,
    address,
    key: bytes,
    *,
    nodes: Optional[int] = None,
    planner: Optional[Planner] = None,
    progress: Optional[Callable[[LinkStatus], None]] = None,
    connect_timeout: float = 5.0,
    source=None,
    wrap: Optional[Callable] = None,
) -> FlightResult:
    """Fly a scenario closed loop against a robot server, in real time.

    Parameters
    ----------
    scenario : Scenario
        Closed-loop settings from ``controller``; limits, link settings and
        camera from ``robot``.
    address : (str, int)
        The robot server.
    key : bytes
        The 32-byte pre-shared key.
    nodes, planner : optional
        As for :func:`~pursuit_ocp.mission.loop.run_mission`.
    progress : callable, optional
        ``progress(LinkStatus)`` about once a second.
    connect_timeout : float, optional
        How long to wait for the robot's first answer, s.
    source : MeasurementSource, optional
        Where the measurements come from (default: the client's simulated camera),
        e.g. a :class:`~pursuit_ocp.camera.source.LiveSource`.
    wrap : callable, optional
        ``wrap(robot) -> Robot``: what the loop flies instead of the UDP robot
        itself (e.g. :class:`~pursuit_ocp.camera.source.MarkerPosedRobot`).

    Returns
    -------
    FlightResult

    Raises
    ------
    LinkError
        The robot did not answer the handshake.
    """
    nodes = scenario.solver.nodes if nodes is None else int(nodes)
    planner = default_planner(scenario, nodes) if planner is None else planner
    with UdpRobot(scenario, address, key, progress=progress) as robot:
        robot.connect(connect_timeout)
        flown = robot if wrap is None else wrap(robot)
        mission = run_mission(
            scenario,
            robot=flown,
            planner=planner,
            nodes=nodes,
            on_plan=robot.follow,  # every plan in force goes to the robot
            source=source,
        )
        robot.stop()
        return FlightResult(mission, robot.status(), tuple(robot.events))
