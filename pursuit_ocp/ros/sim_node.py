"""The simulated robot as a ROS 2 node: the unicycle plant, its odometry and its camera.

:class:`RosRobotSim` runs the scenario's
:class:`~pursuit_ocp.mission.plant.SimulatedUnicycle` in real time (one step of
``robot.sim_step`` per tick, 50 Hz by default) on the topics of
:mod:`pursuit_ocp.ros.names`:

* it applies the latest ``cmd_vel`` (saturated by the plant) and publishes
  ``odom`` every tick: the odometry pose estimate and the true speed;
* it publishes the target and every obstacle as the plant's camera sees
  them (:class:`~pursuit_ocp.mission.camera.SimulatedCamera`: ground truth plus
  ``robot.camera_std`` noise, every ``controller.sample_period``, delivered
  ``robot.camera_latency`` after capture), stamped with the capture time;
* the world is held still until the first ``cmd_vel``: until then the first
  frame (the t = 0 positions, stamped with the time it was taken) is
  republished every ``sample_period``, and the log's ``t_mission`` is -1. That
  first command is mission time 0. A world held still has no motion to show
  before it: the camera's ``controller.lead_in_frames`` are not published;
* watchdog: with no ``cmd_vel`` for ``robot.watchdog_timeout`` s the robot
  ramps to a stop at ``robot.stop_deceleration`` (turn rate 0) and stays at rest
  until a command arrives. A non-finite command is dropped and counted.

Units: s, m, rad, m/s.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Optional

import rclpy
from rclpy.executors import SingleThreadedExecutor

from ..bridge.messages import Mode
from ..mission.plant import BrakingUnicycle
from ..scenario.config import Scenario
from . import convert as cv
from .names import DEFAULT_NAMESPACE, QOS, RosTopics
from .planner_node import make_context
from .robot_log import RobotLogBook

__all__ = ["RosRobotSim"]

_REST = 1e-3  # m/s: at rest


class RosRobotSim:
    """The simulated robot node (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Start pose, ``robot`` section, camera settings and the ground truth.
    namespace : str, optional
        Topic namespace.
    clock, wall_clock : callable, optional
        Monotonic and Unix clocks, s.
    """

    def __init__(
        self,
        scenario: Scenario,
        namespace: str = DEFAULT_NAMESPACE,
        *,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
    ):
        self.scenario, self.cfg = scenario, scenario.robot
        self.topics = RosTopics.of(namespace, [o.name for o in scenario.obstacles], scenario.source)
        self.clock, self.wall_clock = clock, wall_clock
        self.plant = BrakingUnicycle.from_scenario(scenario)
        self.plant.brake_deceleration = self.cfg.stop_deceleration
        # the first frame, delivered at t = 0 (the world held still before the mission has
        # no motion to show: no controller.lead_in_frames here)
        self.still = [m for m in self.plant.measurements() if m.t >= 0.0]
        self._still_wall = wall_clock()
        self.mode = Mode.IDLE
        self.log = RobotLogBook()
        self._cmd = (0.0, 0.0)
        self._omega = 0.0
        self._epoch: Optional[float] = None  # monotonic time of mission t = 0
        self._epoch_wall: Optional[float] = None
        self._last_cmd = -math.inf
        self._steps = 0
        self._next_still = -math.inf
        self._ctx = make_context()
        self.node = rclpy.create_node("pursuit_robot_sim", context=self._ctx)
        self._make_topics()
        self._executor = SingleThreadedExecutor(context=self._ctx)
        self._executor.add_node(self.node)

    def _make_topics(self) -> None:
        node, tp = self.node, self.topics
        node.create_subscription(cv.Twist, tp.cmd_vel, self._on_cmd, cv.qos(QOS["cmd_vel"]))
        self._odom_pub = node.create_publisher(cv.Odometry, tp.odom, cv.qos(QOS["odom"]))
        self._point_pub = {
            ("target", ""): node.create_publisher(cv.PointStamped, tp.target, cv.qos("sensor"))
        }
        for name, topic in tp.obstacles.items():
            self._point_pub[("obstacle", name)] = node.create_publisher(
                cv.PointStamped, topic, cv.qos("sensor")
            )
        node.create_timer(self.cfg.sim_step, self._on_tick)

    def _event(self, text: str) -> None:
        self.log.event(self.wall_clock(), self._t_mission(), text)

    def _t_mission(self) -> float:
        return self.plant.time if self._epoch is not None else -1.0

    def _on_cmd(self, msg) -> None:
        vals = cv.read_twist(msg)
        if vals is None:
            self.log.dropped += 1
            return
        self.log.cmd_t_wall.append(self.wall_clock())
        self._cmd, self._last_cmd = vals, self.clock()
        if self._epoch is None:
            self._epoch, self._epoch_wall = self._last_cmd, self.log.cmd_t_wall[-1]
            self._event("first cmd_vel: mission time 0")
        if self.mode != Mode.TRACKING:
            self._event("tracking cmd_vel" + ("" if self.mode == Mode.IDLE else " (resumed)"))
            self.mode = Mode.TRACKING

    def _step(self, now: float, dt: float) -> None:
        """One plant step of ``dt`` s from monotonic ``now``: watchdog, command, camera."""
        cfg, plant = self.cfg, self.plant
        if self.mode == Mode.TRACKING and now - self._last_cmd > cfg.watchdog_timeout:
            self._event(f"watchdog: no cmd_vel for {cfg.watchdog_timeout:g} s, stopping")
            self.mode = Mode.STOPPING
        v_now = float(plant.true_state()[3])
        if self.mode == Mode.TRACKING:
            v, w = self._cmd
            plant.braking = False
        else:
            v, w = max(0.0, v_now - cfg.stop_deceleration * dt), 0.0
            plant.braking = True
            if self.mode == Mode.STOPPING and v_now <= _REST:
                self._event("at rest")
                self.mode = Mode.STOPPED
        _, self._omega = plant.command(v, w)
        plant.advance(dt)
        self._steps += 1
        assert self._epoch_wall is not None  # steps run from the first cmd_vel on
        for m in plant.measurements():
            self._point_pub[(m.kind, m.name)].publish(
                cv.point_msg(self._epoch_wall + m.t, *m.position)
            )

    def _on_tick(self) -> None:
        now, dt = self.clock(), self.cfg.sim_step
        if self._epoch is None:
            if now >= self._next_still:  # the world held still
                self._next_still = now + self.scenario.controller.sample_period
                for m in self.still:
                    self._point_pub[(m.kind, m.name)].publish(
                        cv.point_msg(self._still_wall, *m.position)
                    )
        else:
            # every step due by now (a late tick catches up: the plant time stays wall time)
            due = int(math.floor((now - self._epoch) / dt + 1e-9)) - self._steps
            for _ in range(max(due, 0)):
                self._step(self._epoch + self._steps * dt, dt)
        x, y, th = self.plant.pose()
        state = self.plant.true_state()
        wall = self.wall_clock()
        self._odom_pub.publish(cv.odom_msg(wall, x, y, th, state[3], self._omega))
        self.log.row(wall, self._t_mission(), state, int(self.mode))

    def spin(self, should_stop: Callable[[], bool]) -> None:
        """Run until ``should_stop()`` is true (checked at least every 50 ms)."""
        while not should_stop():
            self._executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        """Shut the node and its context down."""
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._ctx)
