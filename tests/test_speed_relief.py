"""controller.speed_relief: after replans that adopted no plan, the speed barrier gives way.

The barrier's v_max is a preference of the cost; the robot's saturation speed is its limit.
The tests check the barrier of each replan against the closed form
v_max + (0.999 max_speed - v_max)(1 - 2^-k) after k replans in a row adopted nothing, read
off the same mission flown with the relief off, and that the margins never move with it.
"""

from pathlib import Path

import pytest

from pursuit_ocp import run_mission
from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.planning.plan import default_planner
from shipped import ex3a

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: The window in which the stand-in solver refuses a slow barrier, s.
START, STOP = 2.0, 5.0


def needing_speed(sc, v_needed):
    """The default planner behind a solver that, between START and STOP, fails (raises)
    on every problem whose barrier v_max is below ``v_needed`` m/s."""
    inner = default_planner(sc)

    def planner(data, initial_guesses=None, budget=None):
        if START <= data.t0 < STOP and data.v_max < v_needed:
            raise RuntimeError(f"v_max {data.v_max:.3g} < {v_needed:.3g} m/s")
        return inner(data, initial_guesses=initial_guesses, budget=budget)

    return planner


def window(mission):
    return [r for r in mission.replans if START <= r["t"] < STOP]


def test_replans_that_adopt_nothing_raise_the_barrier_halfway_to_the_saturation_speed():
    base = ex3a(speed_relief=False)
    v0 = window(run_mission(base))[0]["v_max"]  # the scenario's barrier there
    top = 0.999 * base.robot.max_speed
    need = v0 + 0.6 * (top - v0)  # the second relief (3/4 of the way) is enough, the first not
    off = window(run_mission(base, planner=needing_speed(base, need)))
    assert off and all(r["fallback"] for r in off)  # without the relief nothing is adopted
    assert all(r["v_max"] == pytest.approx(v0) for r in off)

    sc = ex3a(speed_relief=True)
    on = window(run_mission(sc, planner=needing_speed(sc, need)))
    first = next(i for i, r in enumerate(on) if not r["fallback"])
    assert first == 2
    for r, same in zip(on[: first + 1], off):
        assert r["t"] == same["t"]  # the same mission until the relief adopts a plan
        assert r["margins"] == same["margins"]  # faster, never closer
    k = 0  # replans in a row that adopted nothing, before each one of the window
    for r in on:
        relieved = v0 + (top - v0) * (1 - 0.5**k)
        assert r["v_max"] == pytest.approx(relieved, rel=1e-12), r["t"]
        assert r["fallback"] == (relieved < need), r["t"]
        k = k + 1 if r["fallback"] else 0  # an adopted plan resets the relief
    assert len(on) > first + 1  # a replan after the adopted one: the reset was checked


def test_speed_relief_must_be_a_bool():
    with pytest.raises(ScenarioError, match=r"controller\.speed_relief"):
        ex3a(speed_relief="yes")
