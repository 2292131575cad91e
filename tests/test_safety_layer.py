"""The safety layer on its own: against geometry and the unicycle's limits.

Each test flies a unicycle (speed, turn-rate and acceleration limits, Euler steps of the
control period, integrated here) with the layer's verdict at every step, and judges the
clearance against the true obstacle motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pursuit_ocp.mission.safety import COMMIT, SafetyLayer
from pursuit_ocp.mission.uncertainty import spread
from pursuit_ocp.scenario.config import IntentConfig

V_LIM, W_LIM, A_LIM = 1.5, math.radians(300.0), 3.0
RISK = 0.05
DT = 0.05  # the control period, s


def layer():
    return SafetyLayer(V_LIM, W_LIM, A_LIM, lookahead=1.0, risk=RISK)


def at(point):
    """The prediction of an object seen at ``point`` that is taken to stand still."""
    p = np.asarray(point, dtype=float)
    return lambda t: np.tile(p, (np.size(t), 1))


def step(state, command):
    """One control period of the unicycle ``(x, y, theta, v)`` under ``command``."""
    x, y, th, v = state
    v_cmd = float(np.clip(command[0], 0.0, V_LIM))
    w = float(np.clip(command[1], -W_LIM, W_LIM))
    v_new = v + float(np.clip(v_cmd - v, -A_LIM * DT, A_LIM * DT))
    mid = th + 0.5 * w * DT
    ds = 0.5 * (v + v_new) * DT
    return (x + ds * math.cos(mid), y + ds * math.sin(mid), th + w * DT, v_new)


def test_a_command_with_room_to_spare_passes_unchanged():
    verdict = layer().check(0.0, (0.0, 0.0, 0.0, 1.0), (1.0, 0.0), [at((4.0, 0.0))], [0.3], [None])
    assert not verdict.intervened and verdict.command == (1.0, 0.0)
    assert verdict.clearance == pytest.approx(3.7)


def test_the_robot_stops_short_of_a_static_margin_it_drives_at():
    # full speed straight at a known static obstacle: braking takes v^2 / 2a = 0.375 m, so a
    # layer that waits until the last moment still has to begin before x = 1.7 - 0.375
    center, margin = np.array([2.0, 0.0]), 0.3
    state, sl, least = (0.0, 0.0, 0.0, V_LIM), layer(), np.inf
    for k in range(80):
        verdict = sl.check(k * DT, state, (V_LIM, 0.0), [at(center)], [margin], [None])
        state = step(state, verdict.command)
        least = min(least, math.hypot(state[0] - center[0], state[1] - center[1]) - margin)
    assert least >= 0.0
    assert state[0] > 0.5  # it went as far as it safely could, not stopping at once


def test_an_obstacle_seen_once_is_fled_straight_away_at_full_speed():
    # an obstacle behind the robot, 0.15 m outside its margin, seen once: its velocity is not
    # known, so its uncertainty grows at the speed prior (1.22 m/s at 95 %) and no command
    # keeps the whole of it. The command that keeps the most of it in the worst case is
    # straight away from it at full speed; holding still (the plan's command) would let an
    # obstacle closing at 0.8 m/s into the margin after 0.15 / 0.8 = 0.19 s.
    seen, margin, closing = np.array([-0.45, 0.0]), 0.3, 0.8
    intent = IntentConfig()
    uncertainty = spread([0.0], intent, sigma_m=0.01, accel=0.05, speed_prior=0.5, horizon=3.0)
    state, sl, least = (0.0, 0.0, 0.0, 0.0), layer(), np.inf
    for k in range(12):  # until a second frame would bring its velocity
        t = k * DT
        verdict = sl.check(t, state, (0.0, 0.0), [at(seen)], [margin], [uncertainty])
        if k == 0:  # straight on; any speed beyond what COMMIT s of acceleration reach is
            # the same motion, and the nearest of those to the tracked command is taken
            assert verdict.intervened
            assert verdict.command == pytest.approx((A_LIM * COMMIT, 0.0))
            assert sl.backup_command(verdict.backup) == pytest.approx([V_LIM, 0.0])
        state = step(state, verdict.command)
        true = seen + np.array([closing * (t + DT), 0.0])  # it was coming straight on
        least = min(least, math.hypot(state[0] - true[0], state[1] - true[1]) - margin)
    # straight away at the acceleration limit: 0.15 - 0.8 t + 1.5 t^2, least 0.043 m
    assert least == pytest.approx(0.15 - 0.8**2 / (4 * 1.5), abs=0.02)
    assert least > 0.0
