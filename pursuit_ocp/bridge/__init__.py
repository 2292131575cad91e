"""The UDP robot bridge: the datagram protocol, the client (a Robot adapter) and the server."""
from .client import FlightResult, LinkStatus, UdpRobot, fly_mission, parse_robot_url
from .protocol import load_key
from .server import RobotServer

__all__ = ["UdpRobot", "LinkStatus", "FlightResult", "fly_mission", "parse_robot_url",
           "load_key", "RobotServer"]
