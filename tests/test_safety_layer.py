"""The safety layer on its own: against geometry and the unicycle's limits.

Each test flies a unicycle (speed, turn-rate and acceleration limits, Euler steps of the
control period, integrated here) with the layer's verdict at every step, and judges the
clearance against the true obstacle motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pursuit_ocp.mission.safety import SafetyLayer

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


@pytest.mark.parametrize("halts", [False, True])
def test_an_obstacle_that_halts_between_frames_is_kept_clear_of_with_the_halt_hypothesis(halts):
    # an obstacle seen crossing the robot's lane at 1 m/s (x = 2, y = -0.4, -0.2, 0 at
    # t = -0.4, -0.2, 0) stops unseen at t = 0.05, on the lane: the prediction carries it
    # on up and out of the way; the truth stands at (2, 0.05) until the frame at 0.4 s is
    # delivered at 0.5 s, when the robot, at 1.5 m/s from x = 0.9, is 0.25 m from its margin
    from pursuit_ocp.mission.intent import predict
    from pursuit_ocp.scenario.config import IntentConfig

    margin, intent = 0.3, IntentConfig(method="least-squares", degree=1, window=4)
    times = [-0.4, -0.2, 0.0]
    seen = predict(times, [(2.0, -0.4), (2.0, -0.2), (2.0, 0.0)], intent)
    halted = predict(times + [0.4], [(2.0, -0.4), (2.0, -0.2), (2.0, 0.0), (2.0, 0.05)], intent)
    truth = np.array([2.0, 0.05])  # from t = 0.05 on
    sl = SafetyLayer(V_LIM, W_LIM, A_LIM, lookahead=1.0, risk=None, halts=halts)
    state, least = (0.9, 0.0, 0.0, V_LIM), np.inf
    for k in range(40):
        t = k * DT
        late = t >= 0.5 - 1e-9  # the frame of 0.4 s is delivered 0.1 s late
        prediction, newest = (halted, (2.0, 0.05)) if late else (seen, (2.0, 0.0))
        verdict = sl.check(t, state, (V_LIM, 0.0), [prediction], [margin], [None], seen=[newest])
        state = step(state, verdict.command)
        if t + DT >= 0.05:
            least = min(least, math.hypot(state[0] - truth[0], state[1] - truth[1]) - margin)
    if halts:
        assert least >= -1e-3
    else:  # on the prediction alone it finds out too late: braking needs 0.375 m
        assert least < -0.05


def test_a_robot_inside_one_margin_gets_out_without_entering_another():
    # inside A's margin by 0.2 m, B's margin 0.2 m ahead, the tracked command full speed at B:
    # every barrier keeps its own floor, so A's clearance never falls below -0.2 and B's never
    # below 0 (one floor for all, min(0, h(0)), lets it into B as deep as it still is in A)
    a, b = np.array([0.0, 0.0]), np.array([0.8, 0.0])
    margins = [0.5, 0.3]
    state, sl = (0.3, 0.0, 0.0, 0.0), layer()
    least_a = least_b = np.inf
    for k in range(40):
        verdict = sl.check(k * DT, state, (V_LIM, 0.0), [at(a), at(b)], margins, [None, None])
        state = step(state, verdict.command)
        least_a = min(least_a, math.hypot(state[0] - a[0], state[1] - a[1]) - margins[0])
        least_b = min(least_b, math.hypot(state[0] - b[0], state[1] - b[1]) - margins[1])
    assert least_a >= -0.2 - 1e-9
    assert least_b >= -1e-3
    # it went on toward B as far as B's margin lets it (0.5 m), not stopping at once
    assert state[0] > 0.4


def test_the_halt_hypothesis_does_not_grow_under_a_command_it_vouched_for():
    # no new frame: an obstacle seen at (2, 0) leaving the robot's lane at 1 m/s, its
    # position's uncertainty growing (sigma 0.01 m + 0.1 m/s); the robot drives at where it
    # was seen. Flown with the rollouts' own steps, a command the layer vouches for at t keeps
    # the robot outside every barrier at t + DT as the layer will judge it then (forward
    # invariance): the halt stretch at each time of the look-ahead is the one the layer will
    # hold at that time. With the margin of now for the whole stretch, it grew under the
    # robot at every step.
    from pursuit_ocp.mission.uncertainty import Spread

    grid = np.linspace(0.0, 2.0, 21)
    sigma = 0.01 + 0.1 * grid
    spread = Spread(grid=grid, sigma=sigma, noise=np.full_like(grid, 0.01), accel=0.1)

    def leaving(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.column_stack([np.full(t.shape, 2.0), t])

    leaving.t_last = 0.0
    sl = SafetyLayer(V_LIM, W_LIM, A_LIM, lookahead=1.0, risk=RISK, halts=True)
    state, clearances = (0.0, 0.0, 0.0, 1.0), []
    for k in range(40):
        verdict = sl.check(
            k * DT, state, (V_LIM, 0.0), [leaving], [0.3], [spread], seen=[(2.0, 0.0)]
        )
        clearances.append(verdict.clearance)
        state = step(state, verdict.command)
    assert clearances[0] > 0 and min(clearances) >= -1e-6, np.round(clearances, 4)
