"""The UDP robot bridge: the datagram protocol, the client (a Robot adapter) and the server."""

from .client import FlightResult, fly_mission, parse_robot_url
from .keys import load_key
from .server import RobotServer
from .udp_robot import LinkStatus, UdpRobot

__all__ = [
    "UdpRobot",
    "LinkStatus",
    "FlightResult",
    "fly_mission",
    "parse_robot_url",
    "load_key",
    "RobotServer",
]
