"""The ROS 2 adapter: the planner as a node and the simulated robot as a node.

The nodes themselves (:mod:`pursuit_ocp.ros.planner_node`,
:mod:`pursuit_ocp.ros.sim_node`, :mod:`pursuit_ocp.ros.flight`) need the
``ros`` extra (rclpy) and are imported only when used; this package imports
without it and registers ``robot.kind: ros``. Topics and QoS:
:mod:`pursuit_ocp.ros.names`.
"""

from .names import DEFAULT_NAMESPACE, QOS, RosTopics, parse_ros_robot, topic_token
from .robot_log import cmd_timing, judge_log

__all__ = [
    "DEFAULT_NAMESPACE",
    "QOS",
    "RosTopics",
    "parse_ros_robot",
    "topic_token",
    "judge_log",
    "cmd_timing",
]
