"""The anytime multi-start search under a budget, and the first plan's deadline.

Independent predictions: the work units of the Newton solves alone (counted by an
unbinding budget on the same problem, the work clock being deterministic), the
failover's price (``planning.budget``), and the scenario's ``first_plan_budget``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pursuit_ocp import plan_direct, run_mission, scenario_from_dict
from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.model.problem import problem_from_scenario
from pursuit_ocp.planning import budget as bm
from pursuit_ocp.planning.budget import Budget
from pursuit_ocp.solvers import work as wm
from pursuit_ocp.testing import hard_mission_dict
from shipped import ex3a

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def newton_units(counts: dict) -> float:
    """The work units of the Newton solves a budget counted."""
    return (
        bm.NEWTON_SOLVE_UNITS * counts["newton_solves"]
        + counts["newton_fgh_units"]
        + counts["newton_f_units"]
        + wm.FACTOR_UNITS * counts["newton_factorizations"]
        + wm.HELD_UNITS * counts["newton_held"]
    )


def test_a_budgeted_search_solves_every_start_with_newton_before_any_failover():
    # Hard mission 3 on the 12-interval grid from 8 guesses: Newton's method fails on the
    # sixth ('hurryR'), which the unbudgeted search hands to IPOPT.
    data = problem_from_scenario(scenario_from_dict(hard_mission_dict(3)))
    free = plan_direct(data, nodes=12, max_starts=8)
    assert [bool(s.failover) for s in free.starts] == [False] * 5 + [True] + [False] * 2
    counted = Budget(1e6, "work")  # never binds: counts what each kind of solve costs
    assert plan_direct(data, nodes=12, max_starts=8, budget=counted).cost == free.cost
    need = bm.IPOPT_SOLVE_UNITS + bm.IPOPT_ITERATION_UNITS * bm.FAILOVER_ITERATIONS
    # The Newton solves and a little less than a failover: launched start by start, the
    # sixth start's failover would be affordable (the last two starts' share is still
    # there) and would take the budget from them; Newton's pass first leaves too little.
    tight = Budget((newton_units(counted.counts) + need - 1.0) * bm.UNIT_TIME_S, "work")
    res = plan_direct(data, nodes=12, max_starts=8, budget=tight)
    assert [s.solver for s in res.starts] == ["newton"] * 8
    assert tight.counts["failovers_skipped"] == 1 and tight.counts["ipopt_solves"] == 0
    assert res.success and res.cost == pytest.approx(free.cost, rel=1e-9)
    # With room for it, the failover follows and the search is the unbudgeted one.
    roomy = Budget((newton_units(counted.counts) + need + 60.0) * bm.UNIT_TIME_S, "work")
    again = plan_direct(data, nodes=12, max_starts=8, budget=roomy)
    assert [bool(s.failover) for s in again.starts] == [bool(s.failover) for s in free.starts]


def test_the_first_plan_keeps_to_first_plan_budget():
    unbounded = run_mission(ex3a(first_plan_budget=None)).replans[0]
    assert unbounded["budget_s"] is None and unbounded["work_units"] is None
    counted = run_mission(ex3a(first_plan_budget=1e3)).replans[0]  # the same search, counted
    assert counted["cost"] == unbounded["cost"] and not counted["deadline"]
    # Half the units that search spends: within them, overrun by at most one Newton
    # step's work (the limit is checked after each) and one IPOPT iteration
    units = 0.5 * counted["work_units"]
    first = run_mission(ex3a(first_plan_budget=units * bm.UNIT_TIME_S)).replans[0]
    assert first["budget_s"] == pytest.approx(units * bm.UNIT_TIME_S) and first["deadline"]
    assert 0.5 * units < first["work_units"] <= units + 3 * wm.FGH_UNITS + bm.IPOPT_ITERATION_UNITS
    # ample room: the same first plan as without a budget
    assert run_mission(ex3a(first_plan_budget=1.0)).replans[0]["cost"] == unbounded["cost"]


def test_until_a_plan_is_adopted_a_replan_has_the_largest_replan_budget():
    # Hard mission 11: the first plan finds nothing in its budget and the robot holds. The
    # replan at the second frame has replan_budget_max at once, not the first plan's budget
    # (so that every replan after t = 0 keeps to it), nor the 10 ms one (with which, before
    # the first-plan budget, no replan ever adopted a plan and the mission ended
    # solver_failed, 6.8 m from the target). Blind, as it was found: with the lead-in frames
    # its first plan is found in time.
    raw = hard_mission_dict(11)
    raw["controller"]["lead_in_frames"] = 0
    sc = scenario_from_dict(raw)
    mission = run_mission(sc)
    first, second, third = mission.replans[:3]
    assert first["fallback"] and first["deadline"]  # nothing adopted at t = 0
    assert first["budget_s"] == sc.controller.first_plan_budget == 0.125
    assert second["budget_s"] == sc.controller.replan_budget_max == 0.04
    assert not second["fallback"]  # adopted: from here on the replan budget
    assert third["budget_s"] == sc.controller.replan_budget == 0.010
    assert max(r["budget_s"] for r in mission.replans[1:]) <= sc.controller.replan_budget_max
    assert mission.outcome == "ok"


@pytest.mark.parametrize("value", [0, -0.1, "soon"])
def test_a_bad_first_plan_budget_is_a_one_line_error(value):
    with pytest.raises(ScenarioError, match=r"controller\.first_plan_budget: expected"):
        ex3a(first_plan_budget=value)
