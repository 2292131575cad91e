"""The planner's robot: a ROS 2 robot (odom in, cmd_vel out) behind the Robot interface.

:class:`RosRobot` is a :class:`~pursuit_ocp.mission.robot.Robot` whose pose is
the latest ``odom`` and whose camera is the ``target/point`` and
``obstacles/<token>/point`` topics (see :mod:`pursuit_ocp.ros.names`), so the
shrinking-horizon loop of :mod:`pursuit_ocp.mission.loop` flies it unchanged,
in real time, on the main thread. The ROS side runs on its own executor
thread, so a replan never holds up a command:

* a timer every :data:`CMD_PERIOD` s tracks the plan in force with the
  :class:`~pursuit_ocp.mission.robot.PIDTracker` at the current mission time
  and publishes ``cmd_vel`` (speed capped at the plan's velocity barrier);
* every adopted plan (:meth:`RosRobot.follow`) is published as ``plan`` and
  ``markers``; ``status`` (JSON) goes out twice a second.

The mission clock: 0 when the first command is published (the simulated
robot holds the world still until it arrives), then the monotonic clock.
Measurement stamps are Unix capture times; those from before the first
command are the still frames and count as t = 0. A non-finite message is
dropped and counted. Nothing here prints. Units: s, m, rad, m/s.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque
from typing import Optional

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from ..errors import LinkError
from ..mission.history import MeasurementHistory
from ..mission.robot import Measurement, PIDTracker, Robot
from ..model.solution import Trajectory
from ..scenario.config import Scenario
from . import convert as cv
from .names import DEFAULT_NAMESPACE, FIRST_MESSAGE_TIMEOUT, QOS, RosTopics

__all__ = ["RosRobot", "CMD_PERIOD", "STATUS_PERIOD", "make_context"]

#: Period of the ``cmd_vel`` timer, s (40 Hz).
CMD_PERIOD = 0.025
#: Period of ``status``, s.
STATUS_PERIOD = 0.5


def make_context():
    """A fresh rclpy context, initialised without rclpy's signal handlers."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    return ctx


class RosRobot(Robot):
    """A ROS 2 robot driven through the Robot interface (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Limits, PID gains and the obstacles whose topics are read.
    namespace : str, optional
        Topic namespace, e.g. ``'/pursuit'``.
    progress : callable, optional
        ``progress(status: dict)`` about once a second of flight.
    clock, wall_clock : callable, optional
        Monotonic and Unix clocks, s.

    Raises
    ------
    ScenarioError
        Two obstacle names map to one topic token.
    """

    tracks_plans = True  # commands are recorded only: corrections go as plans

    def __init__(
        self,
        scenario: Scenario,
        namespace: str = DEFAULT_NAMESPACE,
        *,
        progress=None,
        clock=time.monotonic,
        wall_clock=time.time,
    ):
        self.scenario, self.cfg = scenario, scenario.robot
        self.max_speed, self.max_turn_rate = self.cfg.max_speed, self.cfg.max_turn_rate
        self.topics = RosTopics.of(namespace, [o.name for o in scenario.obstacles], scenario.source)
        self.clock, self.wall_clock, self._progress = clock, wall_clock, progress
        self._lock = threading.Lock()
        self._epoch: Optional[float] = None  # monotonic time of mission t = 0
        self._epoch_wall: Optional[float] = None
        self._t = 0.0
        # the latest odometry: (stamp, x, y, theta, v)
        self._odom: Optional[tuple[float, float, float, float, float]] = None
        self._inbox: deque = deque()  # Measurements, oldest first
        self._history = MeasurementHistory([o.name for o in scenario.obstacles])
        self._seen = {"odom": 0, "target": 0, **{n: 0 for n in self.topics.obstacles}}
        self._last_rx = {k: -math.inf for k in self._seen}
        self.dropped = {k: 0 for k in self._seen}
        self._plan: Optional[tuple[Trajectory, float]] = None  # (reference, v_cap)
        self.n_plans = 0
        self._tracker = PIDTracker(self.cfg.pid, self.max_speed, self.max_turn_rate)
        self._last_cmd: Optional[float] = None
        self.cmd_log: list = []  # (monotonic, t, v, omega) published
        self.outcome: Optional[str] = None
        self._next_progress = -math.inf
        self._ctx = make_context()
        try:
            self._make_node(namespace)
        except BaseException:
            rclpy.try_shutdown(context=self._ctx)
            raise
        self._executor = SingleThreadedExecutor(context=self._ctx)
        self._executor.add_node(self.node)
        self._spinner = threading.Thread(target=self._spin, name="ros-executor", daemon=True)
        self._spinner.start()

    def _make_node(self, namespace: str) -> None:
        tp = self.topics
        node = self.node = rclpy.create_node("pursuit_planner", context=self._ctx)
        node.create_subscription(cv.Odometry, tp.odom, self._on_odom, cv.qos(QOS["odom"]))
        node.create_subscription(
            cv.PointStamped, tp.target, self._on_point("target", ""), cv.qos("sensor")
        )
        for name, topic in tp.obstacles.items():
            node.create_subscription(
                cv.PointStamped, topic, self._on_point("obstacle", name), cv.qos("sensor")
            )
        self._cmd_pub = node.create_publisher(cv.Twist, tp.cmd_vel, cv.qos(QOS["cmd_vel"]))
        self._plan_pub = node.create_publisher(cv.Path, tp.plan, cv.qos(QOS["plan"]))
        self._marker_pub = node.create_publisher(cv.MarkerArray, tp.markers, cv.qos(QOS["markers"]))
        self._status_pub = node.create_publisher(cv.String, tp.status, cv.qos(QOS["status"]))
        node.create_timer(CMD_PERIOD, self._on_cmd_timer)
        node.create_timer(STATUS_PERIOD, self.publish_status)

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # the context was shut down under it
            pass

    # -- callbacks (executor thread) ---------------------------------------------
    def _on_odom(self, msg) -> None:
        vals = cv.read_odom(msg)
        if vals is None:
            self.dropped["odom"] += 1
            return
        self._odom = vals
        self._seen["odom"] += 1
        self._last_rx["odom"] = self.clock()

    def _on_point(self, kind: str, name: str):
        key = name if kind == "obstacle" else "target"

        def callback(msg) -> None:
            vals = cv.read_point(msg)
            if vals is None:
                self.dropped[key] += 1
                return
            stamp, x, y = vals
            t = 0.0 if self._epoch_wall is None else max(0.0, stamp - self._epoch_wall)
            self._inbox.append(Measurement(t, kind, name, np.array([x, y])))
            self._seen[key] += 1
            self._last_rx[key] = self.clock()

        return callback

    def _mission(self, mono: float) -> float:
        return mono - self._epoch if self._epoch is not None else self._t

    def _publish_cmd(self, mono: float) -> None:
        """Track the plan in force at the mission time of ``mono``; publish (lock held)."""
        if self._plan is None:
            return
        ref, v_cap = self._plan
        t = self._mission(mono)
        dt = CMD_PERIOD if self._last_cmd is None else max(mono - self._last_cmd, 1e-3)
        v, w = self._tracker(self.pose(), ref.sample(t), dt)
        v, w = self.saturate(min(v, v_cap), w)
        self._cmd_pub.publish(cv.twist_msg(v, w))
        self._last_cmd = mono
        self.cmd_log.append((mono, t, v, w))

    def _on_cmd_timer(self) -> None:
        with self._lock:
            self._publish_cmd(self.clock())

    def status(self) -> dict:
        """Mission time, plans, outcome (None until the end), drops, stale inputs, cmd count."""
        mono = self.clock()
        stale_after = 3 * self.scenario.controller.sample_period + self.cfg.camera_latency
        stale = [k for k, t in self._last_rx.items() if k != "odom" and mono - t > stale_after]
        return {
            "t": round(self._mission(mono), 4),
            "replans": self.n_plans,
            "outcome": self.outcome,
            "commands": len(self.cmd_log),
            "dropped": dict(self.dropped),
            "stale": stale,
            "odom_age": round(mono - self._last_rx["odom"], 4) if self._seen["odom"] else None,
        }

    def publish_status(self, wait: float = 0.0) -> None:
        """Publish :meth:`status` as JSON on ``status``; wait up to ``wait`` s for delivery."""
        self._status_pub.publish(cv.string_msg(json.dumps(self.status())))
        if wait > 0:
            self._status_pub.wait_for_all_acked(Duration(seconds=wait))

    # -- the flight ------------------------------------------------------------------
    def wait_for_inputs(self, timeout: float = FIRST_MESSAGE_TIMEOUT) -> None:
        """Wait for a first message on ``odom``, the target's and every obstacle's topic.

        Raises
        ------
        LinkError
            Some topic had no valid message within ``timeout`` s (one line naming them).
        """
        deadline = self.clock() + timeout
        while self.clock() < deadline:
            if all(self._seen.values()):
                return
            time.sleep(0.02)
        tp = self.topics
        names = {"odom": tp.odom, "target": tp.target, **tp.obstacles}
        missing = [names[k] for k, n in self._seen.items() if not n]
        raise LinkError(
            f"no message on {', '.join(missing)} within {timeout:g} s of start "
            f"(is `pursuit-robot-sim --ros --namespace {tp.namespace}` running "
            f"with this scenario, on this ROS_DOMAIN_ID?)"
        )

    def follow(self, reference: Trajectory, v_cap: float) -> None:
        """Make a plan the one in force; the first starts the mission clock (and the commands).

        Parameters
        ----------
        reference : Trajectory
            The reference to track, in mission time.
        v_cap : float
            Its speed limit (velocity barrier), m/s.
        """
        with self._lock:
            self._plan = (reference, float(min(v_cap, self.max_speed)))
            self.n_plans += 1
            if self._epoch is None:
                self._epoch, self._epoch_wall = self.clock() - self._t, self.wall_clock()
                self._publish_cmd(self.clock())  # mission time 0, for both ends
        self._publish_plan(reference)

    def _publish_plan(self, reference: Trajectory) -> None:
        """``plan`` and ``markers`` for the plan just adopted."""
        wall, t = self.wall_clock(), self._t
        self._plan_pub.publish(cv.path_msg(wall, t, reference))
        try:
            target, obstacles = self._history.predictions(self.scenario.controller.intent)
            times = np.linspace(t, max(t, self.scenario.mission.t_int), 25)
            tracks = [
                np.array([p(tk) for tk in times]).reshape(-1, 2) for p in (target, *obstacles)
            ]
        except (ValueError, IndexError):  # nothing measured yet: no markers this time
            return
        margins = [(*track[0], o.margin) for track, o in zip(tracks[1:], self.scenario.obstacles)]
        end = (float(reference.x[-1]), float(reference.y[-1]))
        self._marker_pub.publish(cv.markers_msg(wall, margins, tracks, end))

    def stop(self, repeats: int = 3) -> None:
        """No plan in force any more: publish a zero Twist ``repeats`` times, 20 ms apart."""
        with self._lock:
            self._plan = None
        for _ in range(repeats):
            self._cmd_pub.publish(cv.twist_msg(0.0, 0.0))
            time.sleep(0.02)
        self._cmd_pub.wait_for_all_acked(Duration(seconds=0.5))

    def close(self) -> None:
        """Stop the executor and shut the node and its context down."""
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._ctx)
        self._spinner.join(timeout=1.0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- Robot interface -------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._t

    def pose(self) -> np.ndarray:
        od = self._odom
        if od is None:
            sc = self.scenario.pursuer
            return np.array([*sc.start, sc.heading])
        return np.array(od[1:4])

    def true_state(self) -> np.ndarray:
        """The robot's own estimate (its odometry) and reported speed."""
        od = self._odom
        return np.array([*self.pose(), max(od[4], 0.0) if od is not None else 0.0])

    def command(self, v: float, omega: float) -> tuple[float, float]:
        """Recorded only: the command timer tracks the plan in force (see :meth:`follow`)."""
        return self.saturate(v, omega)

    def advance(self, dt: float) -> None:
        """Wait until the mission clock has moved on by ``dt`` s of wall time."""
        if self._epoch is None:
            self._epoch, self._epoch_wall = self.clock() - self._t, self.wall_clock()
        if dt > 0:
            time.sleep(max(0.0, self._epoch + self._t + dt - self.clock()))
        self._t = max(self._t, self._mission(self.clock()))
        if self._progress is not None and self.clock() >= self._next_progress:
            self._next_progress = self.clock() + 1.0
            self._progress(self.status())

    def measurements(self) -> list:
        out = []
        while self._inbox:
            out.append(self._inbox.popleft())
        self._history.collect(out)
        return out
