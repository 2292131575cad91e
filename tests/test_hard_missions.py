"""The hard-mission generator (pursuit_ocp.testing.hard): determinism, screen, class shares."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest

from pursuit_ocp import ScenarioError, compute_metrics, plan, scenario_from_dict
from pursuit_ocp.testing import (
    MOTIONS,
    clearances,
    draw_hard_mission,
    hard_mission,
    hard_mission_dict,
    screen_failure,
    start_escape,
)

SHARES = {"static": 1 / 6, "linear": 2 / 6, "accelerating": 1 / 6, "arc": 1 / 6}
SHARES["stop-and-go"] = 1 / 6


def test_same_seed_same_mission():
    assert hard_mission_dict(3) == hard_mission_dict(3)
    assert hard_mission(3) == hard_mission(3)
    assert hard_mission_dict(3) != hard_mission_dict(4)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_screen_holds(seed):
    sc = hard_mission(seed)
    assert sc.controller.mode == "shrinking"
    assert 5 <= sc.mission.t_int <= 11 and 1.0 <= sc.pursuer.v_max <= 1.8
    assert 1 <= len(sc.obstacles) <= 4
    assert all(0.25 <= o.margin <= 0.5 and o.radius == 0.1 for o in sc.obstacles)
    at_start, at_end = clearances(sc)
    assert at_start >= 1.3 and at_end >= 1.3
    assert start_escape(sc)[0] >= 0.0
    open_loop = dataclasses.replace(
        sc, controller=dataclasses.replace(sc.controller, mode="open-loop")
    )
    result = plan(open_loop)
    assert result.success
    m = compute_metrics(result.trajectory, open_loop)
    assert min(m.msm[o.name] - o.margin for o in sc.obstacles) >= 0.05
    assert m.final_miss <= sc.mission.intercept_radius


def _with_one_obstacle(margin, motion):
    """Hard mission 0 with its obstacles replaced by one: (scenario, start, unit heading)."""
    data = hard_mission_dict(0)
    data["obstacles"] = [{"name": "o", "radius": 0.1, "margin": margin, "motion": motion}]
    start = np.array(data["pursuer"]["start"])
    heading = np.radians(data["pursuer"]["heading_deg"])
    return data, start, np.array([np.cos(heading), np.sin(heading)])


def test_the_escape_from_a_static_obstacle_behind_is_one_step_straight_away():
    """Behind the robot at distance D, the least clearance of any manoeuvre is at its first
    step, and the best first step is straight away at full acceleration: D - margin +
    min(a dt, v) dt / 2 exactly (the mean of the speeds before and after the step)."""
    D, margin = 2.0, 0.4
    data, start, ahead = _with_one_obstacle(margin, None)
    data["obstacles"][0]["motion"] = {"type": "static", "position": (start - D * ahead).tolist()}
    sc = scenario_from_dict(data)
    r = sc.robot
    clearance, (_, _, w2, _) = start_escape(sc)
    first_step = 0.5 * min(r.max_acceleration * r.sim_step, r.max_speed) * r.sim_step
    assert clearance == pytest.approx(D - margin + first_step, abs=1e-12)
    assert w2 == pytest.approx(0.0, abs=1e-12)


def test_an_obstacle_closing_faster_than_the_robot_can_move_fails_the_screen():
    """An obstacle that passes through the start at t* = d / u: from rest the robot has moved
    at most a t*^2 / 2 by then (speed a t, each step on the mean speed), so no manoeuvre clears
    the margin by more than that minus the margin; the screen rejects the draw, the
    clearances alone pass."""
    margin, d, u = 0.5, 0.672, 2.8  # t* = 0.24 s, on the 0.02 s steps
    data, start, ahead = _with_one_obstacle(margin, None)
    side = np.array([-ahead[1], ahead[0]])  # across the robot's heading: it cannot run ahead
    heading = float(np.degrees(np.arctan2(-side[1], -side[0])))
    data["obstacles"][0]["motion"] = {
        "type": "linear",
        "start": (start + d * side).tolist(),
        "speed": u,
        "heading_deg": heading,
    }
    sc = scenario_from_dict(data)
    r, t_star = sc.robot, d / u
    bound = r.max_acceleration * t_star**2 / 2 - margin
    assert clearances(sc)[0] >= 1.3
    clearance, _ = start_escape(sc)
    assert -margin <= clearance <= bound + 1e-12 and bound < 0
    assert "no escape" in screen_failure(sc)


def test_seed_20s_first_draw_is_screened_out():
    """Seed 20's first draw faces away from an obstacle 0.32 m from its start 0.45 s later:
    it passes every other part of the screen and has no escape, so hard_mission(20) is a
    later draw."""
    first = scenario_from_dict(draw_hard_mission(np.random.default_rng(20), "hard-20").scenario)
    assert start_escape(first)[0] < 0
    assert "no escape" in screen_failure(first)
    assert hard_mission(20) != first


def _within(count: int, n: int, p: float, sigmas: float = 4.0) -> bool:
    return abs(count - n * p) <= sigmas * np.sqrt(n * p * (1 - p))


def test_draw_ranges_and_shares():
    draws = [draw_hard_mission(np.random.default_rng(seed)) for seed in range(300)]
    kinds = Counter(k for d in draws for k in d.motions)
    n = sum(kinds.values())
    assert set(kinds) == set(MOTIONS)
    for kind, p in SHARES.items():
        assert _within(kinds[kind], n, p), (kind, kinds[kind], n)
    noisy = sum(d.noisy for d in draws)
    assert _within(noisy, len(draws), 1 / 3), noisy
    arcs = sum(d.scenario["target"]["motion"]["type"] == "arc" for d in draws)
    assert _within(arcs, len(draws), 1 / 2), arcs
    for d in draws[:60]:
        data = d.scenario
        start = np.asarray(data["pursuer"]["start"])
        gap = np.hypot(*(start - np.asarray(data["target"]["motion"]["start"])))
        assert 3 <= gap <= 6
        assert (
            (0.02 <= data["robot"]["camera_std"] <= 0.05)
            if d.noisy
            else ("camera_std" not in data["robot"])
        )
        assert 0.1 <= data["target"]["motion"]["speed"] <= 0.45
        try:
            sc = scenario_from_dict(data)
        except ScenarioError:  # only a start or target end inside a margin (the screen's too)
            continue
        _assert_crosses_the_route(sc)


def _assert_crosses_the_route(sc):
    """Each obstacle is within 0.2 m per axis of the straight route's point s at s T_int."""
    T = sc.mission.t_int
    s = np.linspace(0.2, 0.8, 601)
    start = np.asarray(sc.pursuer.start)
    route = start + s[:, None] * (sc.target.motion.position(T) - start)
    for o in sc.obstacles:
        gap = np.abs(o.motion.position(s * T) - route).max(axis=1)
        assert gap.min() <= 0.2 + 1e-9, (o.name, gap.min())
