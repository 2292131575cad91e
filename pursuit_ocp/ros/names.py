"""ROS 2 names, topics and QoS of the pursuit nodes -- no rclpy needed here.

Every topic is relative to a namespace (default ``/pursuit``):

=============================  ==========================  =========  ==================
topic                          type                        QoS        direction (planner)
=============================  ==========================  =========  ==================
``odom``                       ``nav_msgs/Odometry``       sensor     in
``target/point``               ``geometry_msgs/PointStamped``  sensor  in
``obstacles/<token>/point``    ``geometry_msgs/PointStamped``  sensor  in
``cmd_vel``                    ``geometry_msgs/Twist``     command    out
``plan``                       ``nav_msgs/Path``           latched    out
``markers``                    ``visualization_msgs/MarkerArray``  latched  out
``status``                     ``std_msgs/String``         command    out
=============================  ==========================  =========  ==================

QoS: *sensor* is best effort, keep last 5, volatile (a late measurement is
worth less than the next one); *command* is reliable, keep last 10, volatile;
*latched* is reliable, keep last 1, transient local (a viewer that joins late
still gets the plan in force). An obstacle's ``<token>`` is its scenario
name made a valid ROS token by :func:`topic_token`.

Importing this module registers ``robot.kind: ros``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence, Union

from ..errors import ScenarioError
from ..scenario import registry

__all__ = [
    "DEFAULT_NAMESPACE",
    "RosTopics",
    "topic_token",
    "parse_ros_robot",
    "QOS",
    "FIRST_MESSAGE_TIMEOUT",
    "FRAME",
    "check_namespace",
]

registry.register("robot.kind", ("ros",))  # the ROS planner node (pursuit_ocp.ros)

#: The namespace of ``--robot ros``.
DEFAULT_NAMESPACE = "/pursuit"
#: Every input topic must have had a message this long after start, s.
FIRST_MESSAGE_TIMEOUT = 5.0
#: The fixed frame of every pose, path and marker.
FRAME = "odom"
#: QoS kind of every topic (see the module docstring).
QOS = {
    "odom": "sensor",
    "target/point": "sensor",
    "obstacles/*/point": "sensor",
    "cmd_vel": "command",
    "plan": "latched",
    "markers": "latched",
    "status": "command",
}


def topic_token(name: str) -> str:
    """A scenario name as a ROS name token.

    Lower case, every character outside ``[a-z0-9_]`` replaced by ``_``, and a
    leading ``o_`` when it starts with a digit: ``'obstacle-1'`` -> ``'obstacle_1'``,
    ``'2nd'`` -> ``'o_2nd'``.
    """
    token = re.sub(r"[^a-z0-9_]", "_", str(name).lower())
    return f"o_{token}" if not token or token[0].isdigit() else token


def parse_ros_robot(spec: str) -> str:
    """``ros`` -> ``/pursuit``, ``ros:/NS`` -> ``/NS``; ValueError with a one-line reason."""
    text = str(spec)
    if text == "ros":
        return DEFAULT_NAMESPACE
    m = re.fullmatch(r"ros:(/[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*)", text)
    if not m:
        raise ValueError(
            f"expected --robot ros or --robot ros:/NAMESPACE (e.g. ros:/robot1), got {spec!r}"
        )
    return m.group(1)


def check_namespace(namespace: str) -> str:
    """A ROS namespace as given to ``--namespace`` (``/NS`` or ``NS``), with its leading slash.

    Raises
    ------
    ValueError
        Not a valid namespace (one line).
    """
    ns = "/" + str(namespace).strip("/")
    if not re.fullmatch(r"/[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*", ns):
        raise ValueError(f"--namespace: expected a ROS namespace like /pursuit, got {namespace!r}")
    return ns


@dataclass(frozen=True)
class RosTopics:
    """The full topic names of one namespace and one scenario's obstacles.

    Attributes
    ----------
    namespace : str
        E.g. ``'/pursuit'``.
    odom, target, cmd_vel, plan, markers, status : str
        Full topic names.
    obstacles : dict
        Scenario obstacle name -> full topic name, in scenario order.
    """

    namespace: str
    odom: str
    target: str
    cmd_vel: str
    plan: str
    markers: str
    status: str
    obstacles: dict

    @classmethod
    def of(
        cls,
        namespace: str,
        obstacle_names: Sequence[str],
        source: Optional[Union[str, Path]] = None,
    ) -> "RosTopics":
        """The topics of ``namespace`` for these obstacles (of the scenario file ``source``).

        Raises
        ------
        ScenarioError
            Two obstacle names give the same token (one line).
        """
        ns = namespace.rstrip("/")
        seen: dict = {}
        for name in obstacle_names:
            token = topic_token(name)
            if token in seen:
                raise ScenarioError(
                    source,
                    "obstacles",
                    f"names {seen[token]!r} and {name!r} map to the same ROS "
                    f"topic token {token!r}; rename one",
                )
            seen[token] = name
        return cls(
            namespace=ns or "/",
            odom=f"{ns}/odom",
            target=f"{ns}/target/point",
            cmd_vel=f"{ns}/cmd_vel",
            plan=f"{ns}/plan",
            markers=f"{ns}/markers",
            status=f"{ns}/status",
            obstacles={n: f"{ns}/obstacles/{topic_token(n)}/point" for n in obstacle_names},
        )
