"""Homotopy classes of plans and the commitment between them (controller.commitment).

The class helper is checked against geometry worked out by hand (which side of the
direction of travel the obstacle is on when the plan passes it); the commitment on a
constructed replan sequence whose two classes cost nearly the same, so that the
cheapest class alternates from replan to replan.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pursuit_ocp import ProblemData, ScenarioError, Static, scenario_from_dict
from pursuit_ocp.mission import Replanner
from pursuit_ocp.planning.homotopy import NEAR_CLEARANCE, class_changes, passing
from pursuit_ocp.planning.initial import homotopy_guesses
from pursuit_ocp.planning.plan import default_planner
from pursuit_ocp.testing import hard_mission


def _data(obstacle, margin=0.3, t_final=10.0):
    """A problem whose only obstacle follows ``obstacle(t) -> (n, 2)``."""
    return ProblemData(
        start=np.zeros(2),
        t0=0.0,
        t_final=t_final,
        target=lambda t: np.tile([6.0, 0.0], (np.size(t), 1)),
        obstacles=(obstacle,),
        margins=np.array([margin]),
        w_b=np.array([1.0]),
        w_d=1.0,
        w_v=1.0,
        v_max=2.0,
        names=("o",),
    )


def _static(p):
    return lambda t: np.tile(np.asarray(p, float), (np.size(t), 1))


@pytest.mark.parametrize("h", [-1.2, -0.6, -0.35, 0.35, 0.6, 1.2])
@pytest.mark.parametrize("reverse", [False, True])
def test_the_side_is_where_the_obstacle_lies_from_the_direction_of_travel(h, reverse):
    """A plan from one end of a chord to the other through (3, h), past a static obstacle at
    (3, 0): at the pass the obstacle lies at (0, -h) from the robot, so it is on the left
    (+1) exactly when cross(direction of travel, obstacle - robot) > 0."""
    t = np.linspace(0.0, 10.0, 41)
    s = t / 10.0
    x = 6.0 * s if not reverse else 6.0 * (1 - s)
    y = h * np.sin(np.pi * s)
    travel = np.array([-1.0 if reverse else 1.0, 0.0])
    to_obstacle = np.array([0.0, -h])
    expected = int(np.sign(travel[0] * to_obstacle[1] - travel[1] * to_obstacle[0]))
    got = passing(t, x, y, _data(_static([3.0, 0.0]), margin=0.2))
    assert got.sides.tolist() == [expected]
    assert got.clearance[0] == pytest.approx(abs(h) - 0.2, abs=1e-3)  # a polyline
    assert got.time[0] == pytest.approx(5.0, abs=0.25)


@pytest.mark.parametrize("speed, expected", [(0.75, -1), (0.5, +1)])
def test_passing_in_front_of_a_crossing_obstacle_and_behind_it_are_two_classes(speed, expected):
    """An obstacle crosses the route upwards at x = 3 (0.5 m/s, on the route at t = 5 s).
    A robot along the route at 0.75 m/s is at x = 3 at t = 4 s, when the obstacle is still
    0.5 m below: it passes in front, the obstacle on its right (-1); at 0.5 m/s it is there
    at t = 6 s, the obstacle 0.5 m above: behind it, on its left (+1)."""
    t = np.linspace(0.0, 8.0, 81)
    data = _data(lambda tt: np.column_stack([np.full(np.size(tt), 3.0), 0.5 * (tt - 5.0)]))
    got = passing(t, speed * t, np.zeros_like(t), data)
    assert got.sides.tolist() == [expected]


def test_no_side_when_the_plan_only_moves_away_or_stops_before_passing():
    """Closest approach at the start (the obstacle is behind) or at the end (the plan stops
    short of it): the plan passes no obstacle, so there is no side (0)."""
    t = np.linspace(0.0, 10.0, 41)
    away = passing(t, 0.5 * t, 0.1 * t, _data(_static([-0.5, 0.0])))
    short = passing(t, 0.2 * t, 0.01 * t, _data(_static([3.0, 0.0])))
    assert away.sides.tolist() == [0] and away.time[0] == 0.0
    assert short.sides.tolist() == [0] and short.time[0] == 10.0


def test_an_obstacle_the_plan_never_came_near_is_no_switch():
    """Two plans on opposite sides of the obstacle are a switch when the first came within
    NEAR_CLEARANCE of its margin, and not when it kept further away."""
    t = np.linspace(0.0, 10.0, 41)
    bump = np.sin(np.pi * t / 10.0)
    data = _data(_static([3.0, 0.0]), margin=0.3)
    for h, switch in [(0.3 + NEAR_CLEARANCE - 0.05, True), (0.3 + NEAR_CLEARANCE + 0.05, False)]:
        left = passing(t, 0.6 * t, h * bump, data)
        right = passing(t, 0.6 * t, -0.4 * bump, data)
        assert left.sides[0] == -right.sides[0] != 0
        assert class_changes(left, right) == (("o",) if switch else ())
        assert class_changes(right, left) == ("o",)  # the right one came near


def _alternating_replans(commitment, offset=0.02, n=6):
    """Replans 0.2 s apart from the same pose, the obstacle predicted alternately
    ``offset`` m above and below the route to a static target: the cheaper side alternates.
    The planner searches every class at every replan (the homotopy guesses, no warm
    start). Returns the replanner and the log kinds of each replan."""
    sc = hard_mission(5)
    ctl = dataclasses.replace(
        sc.controller, risk=None, tracking_allowance=0.0, replan_budget=None, commitment=commitment
    )
    obs = dataclasses.replace(sc.obstacles[0], margin=0.4, motion=Static(start=(2.5, 0.0)))
    tgt = dataclasses.replace(sc.target, motion=Static(start=(5.0, 0.0)))
    sc = dataclasses.replace(
        sc,
        controller=ctl,
        obstacles=(obs,),
        target=tgt,
        pursuer=dataclasses.replace(sc.pursuer, start=(0.0, 0.0)),
        mission=dataclasses.replace(sc.mission, t_int=8.0),
    )
    base = default_planner(sc)

    def every_class(data, initial_guesses=None, budget=None):
        guesses = tuple(homotopy_guesses(data, sc.solver.nodes, max_starts=8))
        return base(data, initial_guesses=guesses, budget=budget)

    rp = Replanner(sc, every_class, sc.solver.nodes, 1.8, link=False)
    kinds = []
    for k in range(n):
        above = _static([2.5, offset if k % 2 == 0 else -offset])
        notes = rp.replan(0.2 * k, np.zeros(2), tgt.motion.position, (above,))
        kinds.append([note.kind for note in notes])
    return rp, kinds


def test_without_commitment_near_equal_classes_flip_at_every_replan_and_with_it_they_do_not():
    off, off_kinds = _alternating_replans(None)
    on, on_kinds = _alternating_replans(0.1)
    assert all("replan" in k for k in off_kinds + on_kinds)  # every replan adopted a plan
    assert [("class-switch" in k) for k in off_kinds] == [False] + [True] * 5
    assert not any("class-switch" in k for k in on_kinds)
    # Nearly equal: what the commitment kept costs less than 10 % more than the cheapest.
    for plan_on, plan_off in zip(on.plans, off.plans):
        assert plan_on.cost >= plan_off.cost - 1e-9
        assert plan_on.cost - plan_off.cost < 0.1 * max(abs(plan_on.cost), 1.0)
    assert any(p.cost > q.cost + 1e-6 for p, q in zip(on.plans, off.plans))


def test_commitment_is_a_fraction_or_null():
    def scenario(value):
        return {
            "name": "c",
            "mission": {"t_int": 5.0},
            "pursuer": {"start": [0.0, 0.0], "v_max": 1.5},
            "weights": {"w_d": 1.0, "w_v": 1.0, "w_b": 1.0},
            "target": {"motion": {"type": "static", "position": [2.0, 0.0]}},
            "controller": {"mode": "shrinking", "commitment": value},
        }

    assert scenario_from_dict(scenario(None)).controller.commitment is None
    assert scenario_from_dict(scenario(0)).controller.commitment == 0.0
    assert scenario_from_dict(scenario(0.25)).controller.commitment == 0.25
    for bad in (-0.1, 1.0, "x", True):
        with pytest.raises(ScenarioError, match="controller.commitment"):
            scenario_from_dict(scenario(bad))
