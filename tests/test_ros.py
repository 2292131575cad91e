"""The ROS 2 nodes: names and bad input (always), and flights as two processes (with rclpy).

Every flight starts ``pursuit-robot-sim --ros`` and ``pursuit-solve --robot ros`` with
subprocess on its own ``ROS_DOMAIN_ID`` and localhost-only discovery, and kills both in a
``finally``. Ex. 2a closed loop is 5 s of mission, so each flight takes about 10 s.
"""

import importlib.util
import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp.cli.solve import main as solve_main
from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.ros import RosTopics, cmd_timing, judge_log, parse_ros_robot, topic_token
from pursuit_ocp.scenario.loader import load_scenario

ROOT = Path(__file__).resolve().parents[1]
EX2A_CL = ROOT / "scenarios" / "ex2a-closed-loop.yaml"
HAVE_ROS = importlib.util.find_spec("rclpy") is not None
needs_ros = pytest.mark.skipif(not HAVE_ROS, reason="the ros extra (rclpy) is not installed")
_DOMAINS = itertools.count(20 + os.getpid() % 60)  # one ROS_DOMAIN_ID per flight
SOLVE = "from pursuit_ocp.cli.solve import entry_point; entry_point()"
SIM = "from pursuit_ocp.cli.robot_sim import entry_point; entry_point()"


def test_topic_tokens_follow_the_rule():
    assert topic_token("obstacle-1") == "obstacle_1"
    assert topic_token("Crosser") == "crosser"
    assert topic_token("2nd wall") == "o_2nd_wall"
    topics = RosTopics.of("/pursuit", ["obstacle-1", "b"])
    assert topics.obstacles == {
        "obstacle-1": "/pursuit/obstacles/obstacle_1/point",
        "b": "/pursuit/obstacles/b/point",
    }
    assert (topics.odom, topics.cmd_vel) == ("/pursuit/odom", "/pursuit/cmd_vel")


def test_two_names_with_one_token_are_bad_input():
    with pytest.raises(ScenarioError, match="same ROS topic token 'obstacle_1'"):
        RosTopics.of("/pursuit", ["obstacle-1", "Obstacle_1"])


def test_robot_spec_parsing():
    assert parse_ros_robot("ros") == "/pursuit"
    assert parse_ros_robot("ros:/robot1/planner") == "/robot1/planner"
    for bad in ("ros:", "ros:robot", "ros:/1x", "roslaunch"):
        with pytest.raises(ValueError, match="ros:/NAMESPACE"):
            parse_ros_robot(bad)


def test_robot_kind_ros_needs_the_robot_flag(capsys):
    assert solve_main([str(EX2A_CL)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "robot.kind 'ros' needs --robot ros" in line
    assert solve_main([str(EX2A_CL), "--robot", "ros:bad"]) == 2
    assert "ros:/NAMESPACE" in capsys.readouterr().err


@needs_ros
def test_non_finite_messages_are_dropped_and_counted():
    from geometry_msgs.msg import PointStamped, Twist
    from nav_msgs.msg import Odometry

    from pursuit_ocp.ros import convert

    assert convert.read_point(convert.point_msg(1e9 + 0.25, 1.0, 2.0)) == (1e9 + 0.25, 1.0, 2.0)
    bad = PointStamped()
    bad.header.stamp = convert.to_stamp(1e9)
    bad.point.x = math.nan
    assert convert.read_point(bad) is None and convert.read_point(PointStamped()) is None
    odom = convert.odom_msg(1e9, 1.0, 2.0, 0.5, 0.3, 0.0)
    assert np.allclose(convert.read_odom(odom), (1e9, 1.0, 2.0, 0.5, 0.3))
    odom.twist.twist.linear.x = math.inf
    assert convert.read_odom(odom) is None and convert.read_odom(Odometry()) is not None
    twist = Twist()
    twist.angular.z = math.nan
    assert convert.read_twist(twist) is None


def ros_env() -> dict:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(next(_DOMAINS)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def start(code: str, args, env) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", code, *map(str, args)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def start_sim(env, log: Path, *extra) -> subprocess.Popen:
    """The simulated robot, once it is up (its first line printed)."""
    sim = start(SIM, ["--ros", "--scenario", EX2A_CL, "--log", log, *extra], env)
    line = sim.stdout.readline()
    assert "holding the world still" in line, line + sim.stderr.read()
    return sim


def stop_sim(sim: subprocess.Popen, log: Path) -> dict:
    sim.send_signal(signal.SIGINT)
    assert sim.wait(timeout=20) == 0, sim.stderr.read()
    return json.loads(log.read_text())


def kill(*procs) -> None:
    for p in procs:
        if p is not None and p.poll() is None:
            p.kill()
            p.wait(timeout=10)


class Viewer:
    """A node in this process that keeps what the planner publishes on plan, markers, status."""

    def __init__(self, env, monkeypatch):
        import threading

        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from pursuit_ocp.ros import convert
        from pursuit_ocp.ros.planner_node import make_context

        for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
            monkeypatch.setenv(key, env[key])
        self.ctx, self.got = make_context(), {"plan": [], "markers": [], "status": []}
        self.node = rclpy.create_node("viewer", context=self.ctx)
        for topic, kind, qos in (
            ("plan", convert.Path, "latched"),
            ("markers", convert.MarkerArray, "latched"),
            ("status", convert.String, "command"),
        ):
            self.node.create_subscription(
                kind, f"/pursuit/{topic}", self.got[topic].append, convert.qos(qos)
            )
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        threading.Thread(target=self._spin, daemon=True).start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:
            pass

    def close(self):
        import rclpy

        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@needs_ros
def test_the_two_nodes_fly_ex2a_closed_loop(tmp_path, monkeypatch):
    env, log, out = ros_env(), tmp_path / "robot.json", tmp_path / "r.json"
    sim = planner = viewer = None
    try:
        viewer = Viewer(env, monkeypatch)
        sim = start_sim(env, log)
        planner = start(SOLVE, [EX2A_CL, "--robot", "ros", "--json", out], env)
        stdout, stderr = planner.communicate(timeout=90)
        assert planner.returncode == 0, stdout + stderr
        robot = stop_sim(sim, log)
    finally:
        kill(planner, sim)
        if viewer is not None:
            viewer.close()
    got, result = viewer.got, json.loads(out.read_text())
    # At most one plan per adopted replan: on the wall clock a replan over its deadline
    # (controller.replan_budget, 10 ms; a loaded machine) keeps the plan in force unsent.
    # The plan topic is latched with depth 1 (keep-last): on a loaded machine a plan
    # superseded before this viewer's executor takes it is dropped, as for any late joiner.
    adopted = sum(not r["fallback"] for r in result["replans"])
    assert adopted >= 3 and 3 <= len(got["plan"]) <= adopted and len(got["plan"][-1].poses) >= 2
    assert {m.ns for m in got["markers"][-1].markers} == {"margins", "predicted", "target_end"}
    final = json.loads(got["status"][-1].data)
    # The node counts plans put in force: every adopted replan, plus any escape of the
    # safety layer (on a loaded machine fewer replans make their deadline: 4 seen in CI).
    assert final["outcome"] == "ok" and final["replans"] >= adopted
    assert final["dropped"]["odom"] == 0
    scenario = load_scenario(EX2A_CL)
    assert robot["t_mission"][0] == -1.0  # the world held still at first
    executed, metrics, outcome = judge_log(scenario, robot)
    assert outcome == "ok", metrics
    assert executed.t[-1] > 4.0
    rate, gap = cmd_timing(robot, scenario.mission.t_int)
    print(f"cmd_vel {rate:.1f} Hz, longest gap {gap * 1e3:.0f} ms; RMSTE {metrics.rmste:.3f} m")
    assert rate >= 20.0 and gap <= 0.15
    assert result["outcome"] == "ok"


def mission_time(progress_line: str) -> float:
    """The ``t=`` of a progress line of ``pursuit-solve --robot ros`` (-inf if none)."""
    m = re.match(r"\s*t=\s*([0-9.]+) s", progress_line)
    return float(m.group(1)) if m else -math.inf


def read_until(proc: subprocess.Popen, needle, timeout: float) -> str:
    deadline = time.monotonic() + timeout
    seen = ""
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        seen += line
        if not line or needle(line):
            return seen
    return seen


@needs_ros
def test_a_killed_planner_leaves_the_robot_stopped_by_its_watchdog(tmp_path):
    env, log = ros_env(), tmp_path / "robot.json"
    sim = planner = None
    try:
        sim = start_sim(env, log, "--namespace", "/killed")
        planner = start(SOLVE, [EX2A_CL, "--robot", "ros:/killed"], env)
        seen = read_until(planner, lambda ln: mission_time(ln) >= 1.5, 60)
        assert "t=" in seen, seen + planner.stderr.read()
        planner.send_signal(signal.SIGKILL)  # no zero Twist from it
        planner.wait(timeout=10)
        time.sleep(2.5)
        robot = stop_sim(sim, log)
    finally:
        kill(planner, sim)
    cfg = load_scenario(EX2A_CL).robot
    t_wall, v = np.asarray(robot["t_wall"]), np.asarray(robot["v"])
    last_cmd = robot["cmd_t_wall"][-1]
    v_then = float(np.interp(last_cmd, t_wall, v))
    assert v_then > 0.3  # it was moving
    deadline = last_cmd + cfg.watchdog_timeout + v_then / cfg.stop_deceleration + 0.1
    after = t_wall >= deadline
    assert after.sum() > 10 and np.all(np.abs(v[after]) <= 0.05), v[after][:5]
    stopped = t_wall[np.flatnonzero((np.abs(v) <= 0.05) & (t_wall > last_cmd))[0]]
    print(
        f"stopped {stopped - last_cmd:.2f} s after the last cmd_vel (allowed "
        f"{deadline - 0.1 - last_cmd:.2f} s)"
    )
    assert any("watchdog" in e["text"] for e in robot["events"])


@needs_ros
def test_an_obstacle_topic_never_published_is_exit_2_in_one_line(tmp_path):
    env, log = ros_env(), tmp_path / "robot.json"
    ghost = tmp_path / "ghost.yaml"
    ghost.write_text(
        EX2A_CL.read_text().replace(
            "obstacles:\n",
            (
                "obstacles:\n  - {name: Ghost-1, radius: 0.1, margin: 0.3, "
                "motion: {type: static, position: [5.0, 1.0]}}\n"
            ),
            1,
        )
    )
    sim = planner = None
    try:
        sim = start_sim(env, log, "--namespace", "/ghost")
        planner = start(SOLVE, [ghost, "--robot", "ros:/ghost"], env)
        stdout, stderr = planner.communicate(timeout=60)
    finally:
        kill(planner, sim)
    assert planner.returncode == 2, stdout + stderr
    (line,) = stderr.strip().splitlines()
    assert "/ghost/obstacles/ghost_1/point" in line and "within 5 s" in line
    assert "/ghost/target/point" not in line


@needs_ros
def test_the_planner_node_drops_and_counts_non_finite_messages(monkeypatch):
    import rclpy
    from geometry_msgs.msg import PointStamped

    from pursuit_ocp.ros import convert
    from pursuit_ocp.ros.planner_node import RosRobot, make_context

    env = ros_env()
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, env[key])
    ctx = make_context()
    node = rclpy.create_node("fake_robot", context=ctx)
    odom = node.create_publisher(convert.Odometry, "/drop/odom", convert.qos("sensor"))
    target = node.create_publisher(PointStamped, "/drop/target/point", convert.qos("sensor"))
    try:
        with RosRobot(load_scenario(EX2A_CL), "/drop") as robot:
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and not (
                robot.dropped["odom"]
                and robot.dropped["target"]
                and robot.status()["odom_age"] is not None
            ):
                odom.publish(convert.odom_msg(time.time(), math.nan, 0.0, 0.0, 0.0, 0.0))
                target.publish(convert.point_msg(time.time(), 1.0, math.inf))
                odom.publish(convert.odom_msg(time.time(), 3.0, 3.0, 0.0, 0.0, 0.0))
                time.sleep(0.05)
            status = robot.status()
            assert status["dropped"]["odom"] > 0 and status["dropped"]["target"] > 0
            assert np.allclose(robot.pose(), (3.0, 3.0, 0.0))  # the valid ones got through
            assert robot.measurements() == []
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
