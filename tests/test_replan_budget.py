"""The replan deadline: controller.replan_budget, solver.max_time, the work and wall clocks.

Each test checks what the budget promises against something it does not compute:
the wall clock of the loop itself, a second identical run, the unbudgeted search,
and the iteration limit the budget's own constants imply.
"""

import copy
import math
import re
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from pursuit_ocp import plan_direct, run_mission, scenario_from_dict
from pursuit_ocp.app import ScenarioRun
from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.mission.deadline import GRACE_S
from pursuit_ocp.model.problem import problem_from_scenario
from pursuit_ocp.planning import budget as bm
from pursuit_ocp.planning.budget import Budget
from pursuit_ocp.solvers import work as wm
from pursuit_ocp.planning.plan import default_planner, plan
from pursuit_ocp.scenario.schema import scenario_schema
from pursuit_ocp.testing import hard_mission_dict
from shipped import ex3a


SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: Above budget + GRACE_S a wall-clock replan may still take this long: the rest of the
#: replan after the wait (the plan's details) and thread scheduling on a loaded 2-core box.
SLACK_S = 0.03


def after_first(replans):
    return [r for r in replans if r["t"] > replans[0]["t"]]


def test_a_slow_planner_is_cut_off_at_the_wall_clock_deadline():
    budget = 0.05
    sc = ex3a(replan_budget=budget, replan_budget_max=1.5 * budget, budget_clock="wall")
    inner = default_planner(sc)

    def slow(data, initial_guesses=None, budget=None):
        if 2.0 <= data.t0 < 3.0:  # a solver that takes 3 budgets: sleeps, then answers
            time.sleep(3 * sc.controller.replan_budget)
        return inner(data, initial_guesses=initial_guesses, budget=budget)

    mission = run_mission(sc, planner=slow)
    later = after_first(mission.replans)
    assert later, "the mission replanned"
    for r in later:  # each replan within its own budget (grown after one that adopted nothing)
        assert budget <= r["budget_s"] <= sc.controller.replan_budget_max
        assert r["replan_time_s"] <= r["budget_s"] + GRACE_S + SLACK_S, r["t"]
    slow_ones = [r for r in later if 2.0 <= r["t"] < 3.0]
    assert slow_ones and all(r["deadline"] and r["fallback"] for r in slow_ones)
    deadlines = [e for e in mission.log if e.kind == "deadline"]
    assert {e.t for e in deadlines} >= {r["t"] for r in slow_ones}
    # the fallback keeps the plan in force: the entry's plan is the one before it
    for r in slow_ones:
        before = [q for q in mission.replans if q["t"] < r["t"]][-1]
        assert r["plan"] == before["plan"]
    assert mission.log[-2].kind in ("intercepted", "end")  # the mission went on to the end
    assert any(not r["fallback"] for r in later if r["t"] >= 3.0)  # and replanned again


def scrubbed(value):
    """A result JSON without what the wall clock decides (times, the texts quoting them)."""
    if isinstance(value, dict):
        drop = value.get("kind") == "replan"
        return {
            k: scrubbed(v)
            for k, v in value.items()
            if not (k.endswith("time_s") or k.startswith("replan_time") or (drop and k == "text"))
        }
    if isinstance(value, list):
        return [scrubbed(v) for v in value]
    return value


def test_the_work_clock_makes_budgeted_missions_reproducible():
    # A hard mission whose replans the default budget cuts (6 of its 12 when written).
    sc = scenario_from_dict(hard_mission_dict(7))  # defaults: 10 ms, work clock (unicycle)
    assert sc.controller.replan_budget == 0.010 and bm.clock_of(sc) == "work"
    runs = [ScenarioRun.from_mission(sc, run_mission(sc)).to_dict(compact=True) for _ in "ab"]
    assert scrubbed(runs[0]) == scrubbed(runs[1])
    later = after_first(runs[0]["replans"])
    assert any(r["deadline"] for r in later), "the budget binds in this mission"
    assert runs[0]["replans"][0]["budget_s"] == sc.controller.first_plan_budget  # its own
    for r in later:  # what each replan spent is what its counts cost
        w = r["work"]
        units = (
            w["newton_fgh_units"]
            + w["newton_f_units"]
            + wm.FACTOR_UNITS * w["newton_factorizations"]
            + wm.HELD_UNITS * w["newton_held"]
            + bm.IPOPT_ITERATION_UNITS * w["ipopt_iterations"]
            + bm.NEWTON_SOLVE_UNITS * w["newton_solves"]
            + bm.IPOPT_SOLVE_UNITS * w["ipopt_solves"]
            + bm.BATCH_UNITS * w["batches"]
            + bm.GUESS_UNITS * w["guesses"]
            + bm.REPLAN_UNITS * w["replans"]
        )
        assert w["guesses"] >= w["newton_solves"] and w["batches"] > 0
        assert r["work_units"] == pytest.approx(units)
        # every step evaluates the derivatives at least once
        assert w["newton_fgh"] >= w["newton_steps"]
    m = runs[0]["metrics"]
    times = [r["replan_time_s"] for r in later]
    assert m["replan_time_max"] == max(times)
    assert m["replan_time_p50"] == pytest.approx(float(np.median(times)))


def test_a_mission_simulated_in_process_keeps_the_work_clock_whatever_robot_kind_names():
    # robot.kind names the link pursuit-solve flies over; run_mission without a robot
    # simulates it in-process, so the budget stays on the work clock: the same mission as
    # the unicycle's, decision for decision, whatever the machine's load
    data = hard_mission_dict(7)
    sims = [
        scenario_from_dict({**data, "robot": {**data["robot"], "kind": k}})
        for k in ("unicycle", "ros")
    ]
    assert [bm.clock_of(s) for s in sims] == ["work", "wall"]  # judged from the kind alone
    runs = [ScenarioRun.from_mission(s, run_mission(s)).to_dict(compact=True) for s in sims]
    for key in ("replans", "log", "executed", "outcome"):
        assert scrubbed(runs[0][key]) == scrubbed(runs[1][key]), key
    assert any(r["deadline"] for r in after_first(runs[1]["replans"])), "the budget binds"


def cluttered():
    return problem_from_scenario(scenario_from_dict(hard_mission_dict(7)))


def test_the_work_budget_stops_the_multistart_search_with_the_best_so_far():
    data = cluttered()
    full = plan_direct(data, nodes=50, initial_guesses=None)
    from pursuit_ocp.planning.initial import homotopy_guesses

    guesses = tuple(homotopy_guesses(data, 50, max_starts=8))
    everything = plan_direct(data, nodes=50, initial_guesses=guesses)
    one_start = everything.starts[0]
    # a budget for about two starts of this search
    spent = (one_start.evaluations or {}).get("units", one_start.iterations)  # a failover: none
    units = 2.5 * (bm.NEWTON_SOLVE_UNITS + max(spent, 1))
    budget = Budget(units * bm.UNIT_TIME_S, "work")
    cut = plan_direct(data, nodes=50, initial_guesses=guesses, budget=budget)
    assert len(cut.starts) < len(everything.starts) == len(guesses)
    assert cut.deadline.startswith("deadline:") and cut.deadline in cut.message
    assert budget.newton_units() < 1  # not one more step fits (nor the failover)
    assert budget.counts["newton_solves"] == len(cut.starts)
    assert everything.deadline == "" and full.deadline == ""
    if cut.success:  # the best so far can only be worse than the search's best
        assert cut.cost >= everything.cost - 1e-9 * max(1.0, abs(everything.cost))


def test_an_ipopt_solve_stops_at_the_iteration_the_work_budget_allows():
    data = cluttered()
    seconds = 40 * bm.UNIT_TIME_S
    budget = Budget(seconds, "work")
    res = plan_direct(data, nodes=50, backend="ipopt", max_starts=1, budget=budget)
    allowed = (seconds / bm.UNIT_TIME_S - bm.IPOPT_SOLVE_UNITS) / bm.IPOPT_ITERATION_UNITS
    first = res.starts[0]
    assert first.status == "User_Requested_Stop" and not first.success
    assert first.iterations <= math.floor(allowed) + 1
    assert "IPOPT solve stopped" in res.deadline


def test_max_time_bounds_an_open_loop_plan_and_defaults_to_none():
    raw = yaml.safe_load((SCENARIOS / "ex2a-transverse.yaml").read_text())
    sc = scenario_from_dict(raw)
    assert sc.solver.max_time is None
    assert plan(sc).deadline == ""  # the default search is untouched
    bounded = copy.deepcopy(raw)
    full = plan(sc)
    spent = sum(s.evaluations["units"] for s in full.starts if s.evaluations)
    # half the work units the unbounded search's Newton solves took
    bounded["solver"] = {**bounded.get("solver", {}), "max_time": 0.5 * spent * bm.UNIT_TIME_S}
    res = plan(scenario_from_dict(bounded))
    assert res.deadline and len(res.starts) <= len(full.starts)


@pytest.mark.parametrize(
    "section, key, value, expected",
    [
        ("controller", "replan_budget", -0.01, "a finite number > 0, or null (no deadline)"),
        ("controller", "budget_clock", "cpu", "one of 'auto', 'work', 'wall'"),
        ("solver", "max_time", 0, "a finite number > 0, or null (unbounded)"),
    ],
)
def test_the_loader_checks_the_budget_keys(section, key, value, expected):
    raw = yaml.safe_load((SCENARIOS / "ex3a-closed-loop-12.yaml").read_text())
    raw.setdefault(section, {})[key] = value
    with pytest.raises(ScenarioError, match=re.escape(f"{section}.{key}: expected {expected}")):
        scenario_from_dict(raw)
    raw[section][key] = None if key != "budget_clock" else "wall"
    scenario_from_dict(raw)  # null (or a listed clock) is accepted
    props = scenario_schema()["properties"][section]["properties"]
    assert key in props and expected.split(",")[0] in props[key]["description"]


def test_a_failover_stops_at_its_iteration_cap_and_the_next_start_has_the_rest():
    # the same pair: the failover of 'hurryR' converges in n IPOPT iterations without a
    # budget; with a cap of n - 3 it stops there (not the deadline: the budget has room)
    # and 'steadyR' still gives the optimum
    data = problem_from_scenario(scenario_from_dict(hard_mission_dict(3)))
    from pursuit_ocp.planning.initial import homotopy_guesses

    guesses = {g.label: g for g in homotopy_guesses(data, 50, max_starts=8)}
    pair = (guesses["hurryR"], guesses["steadyR"])
    free = plan_direct(data, nodes=50, initial_guesses=pair)
    n = free.starts[0].iterations
    assert free.starts[0].solver == "ipopt" and free.starts[0].success and n > 5
    assert Budget(1.0, "work").failover_cap == bm.FAILOVER_CAP_ITERATIONS
    budget = Budget(1.0, "work", failover_cap=n - 3)
    assert budget.capped(0.5).failover_cap == n - 3  # a budget inside it keeps the cap
    cut = plan_direct(data, nodes=50, initial_guesses=pair, budget=budget)
    stopped, solved = cut.starts
    assert stopped.solver == "ipopt" and not stopped.success
    assert budget.counts["ipopt_iterations"] == n - 3 and budget.counts["ipopt_solves"] == 1
    assert cut.deadline == "" and not budget.expired()
    assert solved.success and cut.cost == free.cost
    with pytest.raises(ValueError, match="failover_cap"):
        Budget(1.0, "work", failover_cap=0)


def test_a_failing_newton_start_leaves_the_rest_to_the_next_start():
    # Hard mission 3's first problem: from 'hurryR' Newton's method fails (16 steps,
    # the guess is outside the domain) and IPOPT converges; from 'steadyR' Newton
    # converges in 6 steps. A failover is launched only if what remains pays for
    # FAILOVER_ITERATIONS IPOPT iterations; else the rest goes to the next start.
    data = problem_from_scenario(scenario_from_dict(hard_mission_dict(3)))
    from pursuit_ocp.planning.initial import homotopy_guesses

    guesses = {g.label: g for g in homotopy_guesses(data, 50, max_starts=8)}
    pair = (guesses["hurryR"], guesses["steadyR"])
    free = plan_direct(data, nodes=50, initial_guesses=pair)
    first, second = free.starts
    assert first.failover.startswith("newton:") and first.solver == "ipopt"
    assert second.solver == "newton" and second.success
    need = bm.IPOPT_SOLVE_UNITS + bm.IPOPT_ITERATION_UNITS * bm.FAILOVER_ITERATIONS
    units = 90.0  # after the failed Newton solve less than a failover needs
    budget = Budget(units * bm.UNIT_TIME_S, "work")
    cut = plan_direct(data, nodes=50, initial_guesses=pair, budget=budget)
    failed, solved = cut.starts
    assert not failed.success and failed.solver == "newton" and failed.failover == ""
    assert units - (bm.NEWTON_SOLVE_UNITS + failed.evaluations["units"]) < need
    assert budget.counts["failovers_skipped"] == 1 and budget.counts["ipopt_solves"] == 0
    assert budget.counts["newton_solves"] == 2 and cut.deadline == ""
    # the next start got its solve: the same optimum as without a budget
    assert cut.success and cut.cost == second.cost == free.cost
    assert solved.iterations == second.iterations
    spent = failed.evaluations["units"] + solved.evaluations["units"]
    setup = bm.BATCH_UNITS + 2 * bm.GUESS_UNITS  # the batch of two guesses
    assert budget.units == pytest.approx(2 * bm.NEWTON_SOLVE_UNITS + setup + spent)
    # with room for a failover it is made, as without a budget
    ample = Budget(
        (need + bm.NEWTON_SOLVE_UNITS + failed.evaluations["units"] + 20) * bm.UNIT_TIME_S, "work"
    )
    full = plan_direct(data, nodes=50, initial_guesses=pair, budget=ample)
    assert [(s.solver, s.iterations) for s in full.starts] == [
        (s.solver, s.iterations) for s in free.starts
    ]
    assert ample.counts["failovers_skipped"] == 0 and ample.counts["ipopt_solves"] == 1


def test_a_replan_that_missed_its_deadline_is_retried_at_the_next_frame():
    sc = scenario_from_dict(hard_mission_dict(7))  # the default budget cuts several replans
    mission = run_mission(sc)
    captures = mission.measurements[("target", "")][0]
    latency, step = sc.robot.camera_latency, sc.robot.sim_step
    unconverged = {e.t for e in mission.log if e.kind == "unconverged"}
    missed = [  # nothing adopted, or a plan not yet converged (after the first plan, whose
        # follow-up is the early replan at the second frame whatever it did)
        (r, nxt)
        for r, nxt in zip(mission.replans[1:], mission.replans[2:])
        if r["deadline"] and (r["fallback"] or r["t"] in unconverged)
    ]
    assert missed, "the budget binds in this mission"
    retries = {e.t for e in mission.log if e.kind == "retry"}
    for r, nxt in missed:
        # the first target frame delivered after the missed replan (capture + latency)
        delivered = min(c + latency for c in captures if c + latency > r["t"] + 1e-9)
        assert delivered - r["t"] < sc.controller.replan_period - 1e-9
        assert abs(nxt["t"] - delivered) <= step + 1e-9, (r["t"], nxt["t"])
    # a retry where the schedule had none (else the scheduled replan is on that frame)
    assert retries and retries <= {nxt["t"] for _, nxt in missed}


def starving(sc, need_budgets, start=2.0, stop=5.0):
    """The default planner behind a solver that, between ``start`` and ``stop`` s, spends
    ``need_budgets`` x ``replan_budget`` of work before it begins (on the work clock)."""
    inner = default_planner(sc)
    units = need_budgets * sc.controller.replan_budget / bm.UNIT_TIME_S

    def slow(data, initial_guesses=None, budget=None):
        if budget is not None and start <= data.t0 < stop:
            budget.charge(units)
        return inner(data, initial_guesses=initial_guesses, budget=budget)

    return slow


@pytest.mark.parametrize("grown", [0.08, 0.02, None])
def test_a_replan_starved_of_its_deadline_gets_twice_the_budget_until_it_adopts(grown):
    # a solver that needs 2.5 budgets before it starts: 1x and 2x are too little, 4x leaves
    # 1.5 budgets (150 work units) for the warm solve; with the growth capped at 2x, or off,
    # nothing is adopted while the solver is slow
    sc = ex3a(replan_budget_max=grown)
    assert bm.clock_of(sc) == "work"
    mission = run_mission(sc, planner=starving(sc, 2.5))
    slow = [r for r in mission.replans if 2.0 <= r["t"] < 5.0]
    budgets = [r["budget_s"] for r in slow]
    if grown == 0.08:
        first = next(i for i, r in enumerate(slow) if not r["fallback"])
        assert budgets[: first + 1] == pytest.approx([0.01, 0.02, 0.04])
        assert all(r["deadline"] and r["fallback"] for r in slow[:first])
        assert not slow[first]["deadline"]
        assert slow[first + 1]["budget_s"] == pytest.approx(0.01)  # reset by the adoption
    else:
        cap = grown or 0.01
        assert all(r["fallback"] and r["deadline"] for r in slow)
        assert budgets == pytest.approx([min(0.01 * 2**k, cap) for k in range(len(slow))])
    after = [r for r in mission.replans if r["t"] >= 5.0]
    assert any(not r["fallback"] for r in after) and after[0]["budget_s"] <= 0.08


def test_replan_budget_max_below_the_budget_is_a_one_line_error():
    with pytest.raises(ScenarioError, match=r"controller\.replan_budget_max: expected null"):
        ex3a(replan_budget=0.02, replan_budget_max=0.01)


def test_a_newton_solve_reports_its_evaluations_and_stops_at_its_work_limit():
    # Hard mission 3's first problem from 'hurryR': Newton's method fails after 16 steps,
    # with line searches (trial points of the cost alone) on the way.
    data = problem_from_scenario(scenario_from_dict(hard_mission_dict(3)))
    from pursuit_ocp.planning.initial import homotopy_guesses
    from pursuit_ocp.solvers.condensed import CondensedFunctions
    from pursuit_ocp.solvers.newton import CondensedNewton

    guess = {g.label: g for g in homotopy_guesses(data, 50, max_starts=8)}["hurryR"]
    newton = CondensedNewton(data.n_obstacles, 50)
    free = newton.solve(data, guess.X)
    ev = free.evaluations
    assert not free.success and ev["fgh"] > free.iterations and ev["f"] > 0
    fgh, f, _ = CondensedFunctions(data.n_obstacles, 50, 1e-4).functions  # what it evaluates
    fgh_price, f_price = wm.prices(fgh.n_instructions(), f.n_instructions())
    assert fgh_price < 0.6 * wm.FGH_UNITS  # no turn term here: cheaper than the unit
    assert ev["fgh_units"] == pytest.approx(fgh_price * ev["fgh"])
    assert ev["f_units"] == pytest.approx(f_price * ev["f"])
    priced = (
        fgh_price * ev["fgh"]
        + f_price * ev["f"]
        + wm.FACTOR_UNITS * ev["factorizations"]
        + wm.HELD_UNITS * ev["held"]
    )
    assert ev["units"] == pytest.approx(priced) and ev["units"] > free.iterations + 1
    # the budget charges the evaluations, not the steps
    budget = Budget(1.0, "work")
    budget.charge_solve(free)
    assert budget.units == pytest.approx(bm.NEWTON_SOLVE_UNITS + ev["units"])
    # a limit stops the iteration within one step's work of it (an evaluation with
    # derivatives at the full step, one at the accepted point, a held step, factorisations)
    limit = 0.5 * ev["units"]
    cut = newton.solve(data, guess.X, max_units=limit)
    assert cut.status == "work limit" and not cut.success
    assert limit <= cut.evaluations["units"] <= limit + 2 * wm.FGH_UNITS + wm.HELD_UNITS + 1.0
    assert cut.iterations < free.iterations
    # without a limit the counts are the same on every run (the work clock's determinism)
    assert newton.solve(data, guess.X).evaluations == ev


def test_a_replan_out_of_budget_adopts_a_feasible_iterate_and_is_retried():
    # Hard mission 7: the default budget stops several warm Newton solves before they
    # converge; their iterates are inside the domain, so they are adopted and retried.
    scenario = scenario_from_dict(hard_mission_dict(7))
    mission = run_mission(scenario)
    unconverged = {e.t for e in mission.log if e.kind == "unconverged"}
    retries = {e.t for e in mission.log if e.kind == "retry"}
    assert unconverged, "the budget stops a solve with a feasible iterate in this mission"
    assert retries, "and the next target frame replans again"
    entries = {r["t"]: r for r in mission.replans}
    for t in unconverged:
        r = entries[t]
        assert r["deadline"] and r["adopted"] and not r["fallback"]
        plan, obstacles = r["plan"], r["predicted"]["obstacles"]
        xy = np.array([plan["x"], plan["y"]])
        # its nodes keep every predicted margin (strictly: the domain's bounds) ...
        for o in obstacles.values():
            assert np.allclose(o["t"], plan["t"])
            gap = np.hypot(xy[0] - o["x"], xy[1] - o["y"]) - o["margin"]
            assert gap.min() > 0.0, (t, gap.min())
        # ... it is slower than v_max and reaches the predicted target end
        assert max(plan["v"]) < r["v_max"]
        assert np.hypot(*(xy[:, -1] - r["target_end"])) < 1e-3
        # and the next target frame replans again (unless it was the mission's last; after
        # the first plan the early replan waits for the second frame, whatever it did)
        later = [q["t"] for q in mission.replans if q["t"] > t and t > mission.replans[0]["t"]]
        frames = mission.measurements[("target", "")][0] + scenario.robot.camera_latency
        after = frames[frames > t + 1e-9]
        assert not later or abs(later[0] - after[0]) <= scenario.robot.sim_step + 1e-9


def test_a_mission_that_flew_only_unconverged_plans_is_judged_by_what_it_flew():
    # Hard mission 512: the default budget cuts every warm start a few steps short of
    # convergence, and each replan adopts its feasible iterate. A plan was produced at
    # every replan (the contract's solver_failed is "no plan could be produced"), so the
    # outcome is the executed path's, recomputed here from the motion laws. (Blind, as it
    # was found: with the lead-in frames its first plan converges; and since a cycling
    # standing set ends as a success, so it does within the default 300-unit first-plan
    # budget: 240 units keep it unconverged.)
    raw = hard_mission_dict(512)
    raw["controller"]["lead_in_frames"] = 0
    raw["controller"]["first_plan_budget"] = 0.1
    sc = scenario_from_dict(raw)
    mission = run_mission(sc)
    assert mission.plans and mission.plan is None  # flown, none converged
    assert all(r["deadline"] for r in mission.replans)
    ex = mission.executed
    for o in sc.obstacles:
        q = o.motion.position(ex.t)
        assert np.min(np.hypot(ex.x - q[:, 0], ex.y - q[:, 1])) >= o.margin
    end = sc.target.motion.position(np.array([ex.t[-1]]))[0]
    assert math.hypot(ex.x[-1] - end[0], ex.y[-1] - end[1]) <= sc.mission.intercept_radius
    assert mission.outcome == "ok"


def test_an_evaluation_is_priced_by_its_size_relative_to_the_unit():
    from pursuit_ocp.solvers.condensed import CondensedFunctions

    # The unit is the closed loop's evaluation: N = 50, two obstacles, the turn term.
    unit = CondensedFunctions(2, 50, 1e-4, turn=True)
    fgh, f, _ = unit.functions
    assert (fgh.n_instructions(), f.n_instructions()) == (
        wm.REFERENCE_FGH_INSTRUCTIONS,
        wm.REFERENCE_F_INSTRUCTIONS,
    )
    assert (unit.evaluations.fgh_price, unit.evaluations.f_price) == (wm.FGH_UNITS, wm.F_UNITS)
    # The multi-start search's coarse grid (N = 12) costs about a quarter of it per step:
    # the instructions grow linearly in N (the N - 1 interior nodes and N intervals).
    coarse = CondensedFunctions(2, 12, 1e-4, turn=True).evaluations
    assert 0.18 < coarse.fgh_price < 0.3 and 0.18 < coarse.f_price / wm.F_UNITS < 0.3
    coarse.fgh, coarse.f, coarse.factorizations, coarse.held = 3, 2, 4, 1
    assert coarse.units() == pytest.approx(
        3 * coarse.fgh_price + 2 * coarse.f_price + 4 * wm.FACTOR_UNITS + wm.HELD_UNITS
    )
