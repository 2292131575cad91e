"""The UDP robot bridge: the robot's watchdog, the commands, and flights over a lossy link."""

import random
import select
import socket
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp.cli import robot_sim as bridge_cli, solve as cli
from pursuit_ocp import LinkError
from pursuit_ocp.bridge.client import fly_mission, parse_robot_url
from pursuit_ocp.bridge.messages import Mode, MsgType, Plan
from pursuit_ocp.bridge.protocol import ClientEndpoint, RobotEndpoint
from pursuit_ocp.bridge.server import RobotServer
from pursuit_ocp.bridge.tracking import plan_piece
from pursuit_ocp.scenario.config import RobotConfig
from pursuit_ocp.scenario.loader import load_scenario
from pursuit_ocp.model.solution import Trajectory

KEY = bytes(range(32))
WALL = 1.8e9
DT = 0.02
EX2A = str(Path(__file__).resolve().parent.parent / "scenarios" / "ex2a-transverse.yaml")


def _straight(plan_id, tm, v=1.5, until=None):
    """The reference x = v t along +x, from tm - 0.1 to tm + 2 s (or ``until``)."""
    end = tm + 2.0 if until is None else until
    t = np.linspace(min(max(tm - 0.1, 0.0), end - 0.2), end, 40)
    return Plan(plan_id, 1.8, tm, np.column_stack([t, v * t, 0 * t, 0 * t, np.full(40, v)]))


def _robot_and_client(**config):
    server = RobotServer(
        KEY, config=RobotConfig(**config), clock=lambda: 0.0, wall_clock=lambda: 0.0
    )
    client = ClientEndpoint(KEY)
    now = 1000.0
    ((ack, _),) = server.handle(client.hello(now, WALL), ("client", 1), now, WALL)
    assert client.open(ack, now).type == MsgType.HELLO_ACK
    return server, client, now


def _drive(server, client, t0, t_end, send_until, plan=_straight, sent=None):
    """Step the robot from mission time t0 to t_end, a fresh plan every 0.1 s until send_until."""
    for k in range(int(round((t_end - t0) / DT))):
        tm = t0 + k * DT
        now = 1000.0 + tm
        if tm <= send_until + 1e-9 and k % 5 == 0:
            data = client.seal(plan(1, tm), now)
            if sent is not None:
                sent.append(data)
            server.handle(data, ("client", 1), now, WALL)
        server.step(now, DT)


def test_watchdog_ramps_to_a_controlled_stop_and_resumes_only_on_fresh_plans():
    cfg = RobotConfig()
    server, client, _ = _robot_and_client()
    sent = []
    _drive(server, client, 0.0, 4.0, send_until=2.0, sent=sent)
    log = server.log()
    tm, v, mode = log.t_mission, log.v, log.mode
    last_plan = 2.0
    v_trip = v[np.searchsorted(tm, last_plan + cfg.watchdog_timeout - DT)]
    assert abs(v_trip - 1.5) < 0.1  # still tracking at full speed
    stopping = np.flatnonzero(mode == Mode.STOPPING)
    trip = stopping[0]
    assert abs(tm[trip] - (last_plan + cfg.watchdog_timeout)) <= 2 * DT
    decel = -np.diff(v[trip - 1 :])
    assert np.all(decel <= cfg.stop_deceleration * DT + 1e-9)  # a ramp, not a jolt
    rest = trip + np.flatnonzero(v[trip:] <= 0.05)[0]
    assert abs((tm[rest] - tm[trip - 1]) - v_trip / cfg.stop_deceleration) <= 2 * DT
    distance = np.hypot(log.x[rest] - log.x[trip - 1], log.y[rest] - log.y[trip - 1])
    assert abs(distance - v_trip**2 / (2 * cfg.stop_deceleration)) <= v_trip * DT
    assert mode[-1] == Mode.STOPPED and v[-1] == 0.0
    # an old plan replayed does not wake it; a fresh one does
    assert server.handle(sent[-1], ("attacker", 2), 1004.0, WALL) == []
    server.step(1004.0, DT)
    assert server.mode == Mode.STOPPED and server.endpoint.rejects["replay"] == 1
    _drive(server, client, 4.0, 5.0, send_until=5.0)
    assert server.mode == Mode.TRACKING and server.log().v[-1] > 1.0


def test_plan_running_out_stops_the_robot():
    cfg = RobotConfig()
    server, client, _ = _robot_and_client()
    _drive(
        server,
        client,
        0.0,
        3.0,
        send_until=3.0,
        plan=lambda pid, tm: _straight(pid, tm, v=1.0, until=1.5),
    )
    log = server.log()
    trip = np.flatnonzero(log.mode == Mode.STOPPING)[0]
    assert abs(log.t_mission[trip] - 1.5) <= 2 * DT
    assert log.mode[-1] == Mode.STOPPED and server.expired_plans > 0
    assert np.all(-np.diff(log.v) <= cfg.stop_deceleration * DT + 1e-9)


# ------------------------------------------------------------------ commands


def test_missing_or_bad_keys_exit_2_with_one_line(tmp_path, capsys):
    sc = tmp_path / "cl.yaml"
    sc.write_text(open(EX2A).read() + "controller: {mode: shrinking}\n")
    assert bridge_cli.main(["--listen", "127.0.0.1:0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "head -c 32 /dev/urandom" in err
    assert cli.main([str(sc), "--robot", "udp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no key file given" in err and "os.urandom(32)" in err
    short = tmp_path / "short.key"
    short.write_bytes(b"k" * 16)
    assert cli.main([str(sc), "--robot", "udp://127.0.0.1:9", "--key-file", str(short)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds 16 bytes, expected exactly 32" in err
    assert bridge_cli.main(["--key-file", str(short)]) == 2
    assert "holds 16 bytes" in capsys.readouterr().err
    good = tmp_path / "robot.key"
    good.write_bytes(KEY)
    assert cli.main([str(sc), "--robot", "tcp://x", "--key-file", str(good)]) == 2
    assert "udp://HOST:PORT" in capsys.readouterr().err
    assert cli.main([EX2A, "--robot", "udp://127.0.0.1:9", "--key-file", str(good)]) == 2
    assert "mode: shrinking" in capsys.readouterr().err
    assert parse_robot_url("udp://localhost:47800") == ("localhost", 47800)


def test_a_silent_robot_is_reported():
    scenario = replace(
        load_scenario(EX2A), controller=replace(load_scenario(EX2A).controller, mode="shrinking")
    )
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as mute:
        mute.bind(("127.0.0.1", 0))
        with pytest.raises(LinkError, match="no valid answer"):
            fly_mission(scenario, mute.getsockname(), KEY, connect_timeout=0.4)


def test_plan_pieces_always_pass_the_robots_checks():
    """Solver round-off (v slightly below 0), the plan's end and beyond: still sendable."""
    scenario = load_scenario(EX2A)
    ref = Trajectory(
        t=np.linspace(0.0, 5.0, 51),
        x=np.linspace(3, 7, 51),
        y=np.full(51, 3.0),
        v=np.full(51, -1e-9),
        theta=np.zeros(51),
        piecewise_constant_controls=True,
    )
    client, robot = ClientEndpoint(KEY), RobotEndpoint(KEY)
    robot.open(client.hello(1.0, WALL), 1.0, WALL)
    client.open(robot.ack(1.0), 1.0)
    cfg = scenario.robot
    for k, tm in enumerate((0.0, 0.03, 2.5, 4.95, 5.0, 5.0 + 1e-4, 7.0)):
        piece = plan_piece(1, ref, 1.8, tm, window=cfg.plan_window, max_speed=cfg.max_speed)
        rx = robot.open(client.seal(piece, 1.1 + k * 1e-3), 1.1 + k * 1e-3, WALL)
        assert rx is not None and np.all(rx.message.samples[:, 4] >= 0)
        assert rx.message.samples[-1, 0] >= min(tm, 5.0) - 1e-6


# ------------------------------------------------------------------ flights


class _Impairment(threading.Thread):
    """A UDP relay on loopback that drops datagrams at random and can black out.

    The client talks to ``address``; datagrams go on to the robot from one
    upstream socket. ``outage = (delay, duration)`` cuts both directions for
    ``duration`` s, starting ``delay`` s after the first PLAN went through.
    Each direction draws its drops from its own seeded stream (so how the two
    interleave in time does not move the drops between them) and counts what it
    relayed and dropped: ``seen[d]`` and ``dropped[d]`` for ``d`` in "up", "down".
    """

    def __init__(self, robot, loss, seed=1, outage=None):
        super().__init__(daemon=True)
        self.robot, self.loss = robot, loss
        self.rng = {"up": random.Random(seed), "down": random.Random(seed + 1)}
        self.seen, self.dropped = {"up": 0, "down": 0}, {"up": 0, "down": 0}
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.address = self.front.getsockname()
        self.outage, self.window = outage, None
        self.client = None
        self.halt = threading.Event()

    def _cut(self, data, direction):
        now = time.monotonic()
        if self.outage and self.window is None and len(data) > 5 and data[5] == MsgType.PLAN:
            self.window = (now + self.outage[0], now + sum(self.outage))
        dark = self.window is not None and self.window[0] <= now < self.window[1]
        cut = self.rng[direction].random() < self.loss or dark
        self.seen[direction] += 1
        self.dropped[direction] += cut
        return cut

    def run(self):
        while not self.halt.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for sock in ready:
                data, addr = sock.recvfrom(4096)
                if sock is self.front:
                    self.client = addr
                    if not self._cut(data, "up"):
                        self.back.sendto(data, self.robot)
                elif self.client is not None and not self._cut(data, "down"):
                    self.front.sendto(data, self.client)

    def close(self):
        self.halt.set()
        self.join(2)
        self.front.close()
        self.back.close()


def _fly(loss, outage=None, scenario=None):
    """Fly ``scenario`` (default: Ex. 2a closed loop) over the real UDP bridge, through an
    impaired relay when ``loss`` or ``outage`` is given: (flight, robot log, relay or None)."""
    if scenario is None:
        scenario = load_scenario(EX2A)
        scenario = replace(scenario, controller=replace(scenario.controller, mode="shrinking"))
    server = RobotServer(
        KEY, config=scenario.robot, start=scenario.pursuer.start, heading=scenario.pursuer.heading
    )
    done = threading.Event()
    address = server.bind("127.0.0.1", 0)
    robot = threading.Thread(target=server.serve, args=(done.is_set,), daemon=True)
    robot.start()
    relay = _Impairment(address, loss, outage=outage) if loss or outage else None
    if relay is not None:
        relay.start()
    try:
        flight = fly_mission(scenario, address if relay is None else relay.address, KEY)
    finally:
        done.set()
        robot.join(2)
        if relay is not None:
            relay.close()
        server.close()
    return flight, server.log(), relay


def test_mission_completes_through_20_percent_loss_each_way():
    flight, log, relay = _fly(loss=0.2)
    assert flight.mission.outcome == "ok"
    assert flight.mission.metrics.intercepted and not flight.mission.metrics.margin_violations
    # Ground truth is the relay's own count. The link's estimate covers the datagrams up to
    # its last feedback; the relay also counted a tail after it (the STOP repeats, a plan in
    # flight, feedback after the client hung up): at most TAIL datagrams each way.
    TAIL = 6
    for direction, estimate in (("up", flight.link.loss_up), ("down", flight.link.loss_down)):
        seen, dropped = relay.seen[direction], relay.dropped[direction]
        assert dropped and abs(estimate - dropped / seen) <= TAIL / seen, (direction, flight.link)
    t_end = flight.mission.executed.t[-1]
    assert not [e for e in log.events if "watchdog" in e["text"] and e["t_mission"] < t_end], (
        log.events,
        flight.events,
        flight.mission.log,
    )


def test_outage_stops_the_robot_and_the_mission_carries_on():
    flight, log, relay = _fly(loss=0.2, outage=(1.0, 1.8))
    wall0 = time.time() - time.monotonic()
    start, end = (w + wall0 for w in relay.window)
    dark = (log.t_wall >= start) & (log.t_wall < end)
    at_rest = log.t_wall[dark & (np.abs(log.v) <= 0.05)]
    assert at_rest.size and at_rest[0] - start <= 1.5  # stopped within 1.5 s
    assert any("watchdog" in e["text"] for e in log.events)
    assert any("(resumed)" in e["text"] for e in log.events)
    assert flight.link.sessions >= 2 and any("re-handshaking" in e for e in flight.events)
    after = log.t_wall >= end + 0.5
    assert np.max(log.v[after]) > 0.5  # moving again
    assert flight.mission.executed.t[-1] >= 4.0  # flown to the end


def test_the_safety_layer_reaches_a_robot_over_the_link_as_an_escape_plan():
    """Seed 20's first hard draw (hard mission 20 until its escape was screened) starts with
    an obstacle, seen once, closing on the robot: the safety layer takes over at once. Over
    the link the robot tracks plans, not commands, so the intervention must reach it as a
    plan: ground truth is the robot's own log, whose path keeps to the escape the layer
    vouched for (its command, then its backup: rebuilt here from the robot's logged state)
    and not to the first plan."""
    from pursuit_ocp.mission.safety import SafetyLayer, Verdict
    from pursuit_ocp import scenario_from_dict
    from pursuit_ocp.testing import draw_hard_mission

    sc = scenario_from_dict(draw_hard_mission(np.random.default_rng(20), "hard-20").scenario)
    flight, log, _ = _fly(0.0, scenario=sc)
    sent = [e for e in flight.mission.log if e.kind == "intervention" and e.data.get("sent_plan")]
    assert sent and sent[0].t < 0.5, flight.mission.log
    first, t0 = sent[0].data, sent[0].t
    layer = SafetyLayer(
        sc.robot.max_speed,
        sc.robot.max_turn_rate,
        sc.robot.max_acceleration,
        sc.controller.safety_lookahead,
        sc.controller.risk,
    )
    backup = next(i for i in range(15) if np.allclose(layer.backup_command(i), first["backup"]))
    planned = np.flatnonzero(np.isfinite(log.t_mission))
    k = planned[np.argmin(abs(log.t_mission[planned] - t0))]
    state = (log.x[k], log.y[k], log.theta[k], log.v[k])
    verdict = Verdict(tuple(first["applied"]), True, 0.0, 0.0, "", backup)
    escape = layer.escape(t0, state, verdict, sc.mission.t_int)
    window = (log.t_mission > t0 + 0.05) & (log.t_mission < t0 + 0.3)
    tt = log.t_mission[window]
    flown = np.column_stack([log.x[window], log.y[window]])
    escaping = np.column_stack(
        [np.interp(tt, escape.t, escape.x), np.interp(tt, escape.t, escape.y)]
    )
    plan = flight.mission.plans[0].trajectory.sample(tt)
    running_on = np.column_stack([plan["x"], plan["y"]])
    apart = np.max(np.hypot(*(escaping - running_on).T))
    assert apart > 0.1  # the escape and the plan part ways
    assert np.max(np.hypot(*(flown - escaping).T)) < 0.5 * apart  # the robot took the escape
    assert np.max(np.hypot(*(flown - running_on).T)) > 0.5 * apart
