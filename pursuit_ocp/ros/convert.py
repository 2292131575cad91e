"""ROS 2 messages to and from plain numbers, and the QoS profiles (needs rclpy).

Only :mod:`pursuit_ocp.ros` imports this module, and only when a ROS node is
made, so ``import pursuit_ocp`` works without the ``ros`` extra. Every reader
returns None for a message with a non-finite field (the caller drops and
counts it). Times are Unix seconds (the ROS system clock), positions m,
angles rad, speeds m/s and rad/s.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped, PoseStamped, Twist
from nav_msgs.msg import Odometry, Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from .names import FRAME

__all__ = [
    "qos",
    "to_stamp",
    "from_stamp",
    "point_msg",
    "read_point",
    "odom_msg",
    "read_odom",
    "twist_msg",
    "read_twist",
    "path_msg",
    "markers_msg",
    "string_msg",
    "Odometry",
    "PointStamped",
    "Twist",
    "Path",
    "MarkerArray",
    "String",
]


#: QoS kind -> (history depth, reliability, durability); the kinds of names.QOS.
_PROFILES = {
    "sensor": (5, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
    "command": (10, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
    "latched": (1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
}


def qos(kind: str) -> QoSProfile:
    """The profile of a QoS kind of :data:`pursuit_ocp.ros.names.QOS`."""
    if kind not in _PROFILES:
        raise ValueError(f"unknown QoS kind {kind!r}")
    depth, reliability, durability = _PROFILES[kind]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=durability,
    )


def to_stamp(wall: float) -> Time:
    """Unix seconds as a ``builtin_interfaces/Time``."""
    sec = math.floor(wall)
    return Time(sec=int(sec), nanosec=min(int(round((wall - sec) * 1e9)), 999_999_999))


def from_stamp(stamp) -> float:
    """A ``builtin_interfaces/Time`` as Unix seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _finite(*values) -> bool:
    return all(math.isfinite(float(v)) for v in values)


def point_msg(wall: float, x: float, y: float) -> PointStamped:
    """A measured position (m) stamped with its capture time ``wall`` (Unix s)."""
    msg = PointStamped()
    msg.header.stamp, msg.header.frame_id = to_stamp(wall), FRAME
    msg.point.x, msg.point.y = float(x), float(y)
    return msg


def read_point(msg) -> Optional[tuple[float, float, float]]:
    """``(capture time (Unix s), x, y)``, or None when not finite."""
    try:
        t, x, y = from_stamp(msg.header.stamp), msg.point.x, msg.point.y
    except (AttributeError, TypeError, ValueError):
        return None
    return (t, float(x), float(y)) if _finite(t, x, y) and t > 0 else None


def odom_msg(wall: float, x: float, y: float, theta: float, v: float, omega: float) -> Odometry:
    """The pose estimate (m, rad) and body velocity (m/s, rad/s) as ``nav_msgs/Odometry``."""
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = to_stamp(wall), FRAME, "base_link"
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation.z = math.sin(0.5 * theta)
    msg.pose.pose.orientation.w = math.cos(0.5 * theta)
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = float(v), float(omega)
    return msg


def read_odom(msg) -> Optional[tuple[float, float, float, float, float]]:
    """``(stamp (Unix s), x, y, theta, v)`` of an Odometry, or None when not finite."""
    try:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        t, v = from_stamp(msg.header.stamp), msg.twist.twist.linear.x
        theta = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y**2 + q.z**2))
    except (AttributeError, TypeError, ValueError):
        return None
    vals = (t, float(p.x), float(p.y), theta, float(v))
    return vals if _finite(*vals, q.x, q.y, q.z, q.w) else None


def twist_msg(v: float, omega: float) -> Twist:
    """A velocity command, m/s and rad/s."""
    msg = Twist()
    msg.linear.x, msg.angular.z = float(v), float(omega)
    return msg


def read_twist(msg) -> Optional[tuple[float, float]]:
    """``(v, omega)`` of a Twist, or None when not finite."""
    try:
        v, w = float(msg.linear.x), float(msg.angular.z)
    except (AttributeError, TypeError, ValueError):
        return None
    return (v, w) if _finite(v, w) else None


def path_msg(wall: float, t0: float, reference, spacing: float = 0.05) -> Path:
    """The plan from mission time ``t0`` to its end, a pose every ``spacing`` s or closer.

    ``reference`` is a :class:`~pursuit_ocp.model.solution.Trajectory` in
    mission time; pose stamps are ``wall`` (Unix s) plus the time from ``t0``.
    """
    msg = Path()
    msg.header.stamp, msg.header.frame_id = to_stamp(wall), FRAME
    t1 = float(reference.t[-1])
    t0 = min(max(float(t0), float(reference.t[0])), t1)
    times = np.linspace(t0, t1, max(2, int(math.ceil((t1 - t0) / spacing)) + 1))
    s = reference.sample(times)
    for k, tk in enumerate(times):
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = to_stamp(wall + tk - t0), FRAME
        pose.pose.position.x, pose.pose.position.y = float(s["x"][k]), float(s["y"][k])
        th = float(s["theta"][k])
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(th / 2), math.cos(th / 2)
        msg.poses.append(pose)
    return msg


def _marker(wall: float, ns: str, mid: int, kind: int, rgba) -> Marker:
    m = Marker()
    m.header.stamp, m.header.frame_id = to_stamp(wall), FRAME
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    return m


def markers_msg(
    wall: float,
    margins: Sequence[tuple[float, float, float]],
    tracks: Sequence[np.ndarray],
    target_end: Sequence[float],
) -> MarkerArray:
    """Margins ``(x, y, margin)`` as discs (m), predicted tracks as line strips (each
    ``(k, 2)``, m; the target's first) and the target end as a sphere."""
    out = MarkerArray()
    for i, (x, y, r) in enumerate(margins):
        m = _marker(wall, "margins", i, Marker.CYLINDER, (1.0, 0.3, 0.2, 0.4))
        m.pose.position.x, m.pose.position.y = float(x), float(y)
        m.scale.x = m.scale.y = 2.0 * float(r)
        m.scale.z = 0.02
        out.markers.append(m)
    for i, track in enumerate(tracks):
        rgba = (0.2, 0.8, 0.2, 1.0) if i == 0 else (1.0, 0.5, 0.0, 1.0)
        m = _marker(wall, "predicted", i, Marker.LINE_STRIP, rgba)
        m.scale.x = 0.03
        m.points = [Point(x=float(px), y=float(py)) for px, py in np.asarray(track)]
        out.markers.append(m)
    m = _marker(wall, "target_end", 0, Marker.SPHERE, (0.1, 0.4, 1.0, 0.9))
    m.pose.position.x, m.pose.position.y = float(target_end[0]), float(target_end[1])
    m.scale.x = m.scale.y = m.scale.z = 0.15
    out.markers.append(m)
    return out


def string_msg(text: str) -> String:
    """A ``std_msgs/String``."""
    return String(data=str(text))
