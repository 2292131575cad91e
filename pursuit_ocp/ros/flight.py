"""A scenario flown closed loop as a ROS 2 node (needs rclpy).

:func:`fly_ros_mission` is the whole flight of ``pursuit-solve S.yaml --robot
ros``: it makes a :class:`~pursuit_ocp.ros.planner_node.RosRobot`, waits for a
first message on every input topic, runs the shrinking-horizon loop of
:func:`~pursuit_ocp.mission.loop.run_mission` on it in real time, and at the
end (T_int, interception, or an interrupt) publishes a zero Twist and the final
status. Nothing here prints. Units: s, m/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..mission.loop import MissionResult, run_mission
from ..planning.plan import Planner, default_planner
from ..scenario.config import Scenario
from .names import DEFAULT_NAMESPACE, FIRST_MESSAGE_TIMEOUT
from .planner_node import RosRobot

__all__ = ["RosFlight", "fly_ros_mission"]


@dataclass(frozen=True)
class RosFlight:
    """A mission flown over ROS 2.

    Attributes
    ----------
    mission : MissionResult
        Executed = the robot's odometry (its own estimate).
    commands : int
        ``cmd_vel`` messages published.
    cmd_rate : float
        Their mean rate over the mission, Hz.
    cmd_max_gap : float
        The longest time between two of them, s.
    dropped : dict
        Non-finite messages dropped, per input (``odom``, ``target``, obstacle names).
    """

    mission: MissionResult
    commands: int
    cmd_rate: float
    cmd_max_gap: float
    dropped: dict


def fly_ros_mission(
    scenario: Scenario,
    namespace: str = DEFAULT_NAMESPACE,
    *,
    nodes: Optional[int] = None,
    planner: Optional[Planner] = None,
    progress: Optional[Callable[[dict], None]] = None,
    first_message_timeout: float = FIRST_MESSAGE_TIMEOUT,
) -> RosFlight:
    """Fly a scenario closed loop against a ROS 2 robot, in real time.

    Parameters
    ----------
    scenario : Scenario
        Closed-loop settings from ``controller``; limits and PID from ``robot``.
    namespace : str, optional
        Topic namespace.
    nodes, planner : optional
        As for :func:`~pursuit_ocp.mission.loop.run_mission`.
    progress : callable, optional
        ``progress(status: dict)`` about once a second.
    first_message_timeout : float, optional
        How long every input topic has for its first message, s.

    Returns
    -------
    RosFlight

    Raises
    ------
    LinkError
        An input topic had no message within ``first_message_timeout``.
    ScenarioError
        Two obstacle names map to one topic token.
    """
    nodes = scenario.solver.nodes if nodes is None else int(nodes)
    planner = default_planner(scenario, nodes) if planner is None else planner
    with RosRobot(scenario, namespace, progress=progress) as robot:
        robot.wait_for_inputs(first_message_timeout)
        try:
            mission = run_mission(
                scenario, robot=robot, planner=planner, nodes=nodes, on_plan=robot.follow
            )
        finally:
            robot.stop()  # the zero Twist, also on an interrupt
        robot.outcome = mission.outcome
        robot.publish_status(wait=0.5)  # reliable: delivered before the node goes
        sent = np.array([row[0] for row in robot.cmd_log])
        gaps = np.diff(sent)
        rate = (len(sent) - 1) / (sent[-1] - sent[0]) if len(sent) > 1 else 0.0
        return RosFlight(
            mission,
            len(sent),
            float(rate),
            float(gaps.max()) if gaps.size else 0.0,
            dict(robot.dropped),
        )
