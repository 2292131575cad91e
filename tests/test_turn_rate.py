"""``solver.turn_rate``: the turn term of the direct method, in both back ends, and the
closed-loop tracking metrics it is judged by."""

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp import ScenarioError, load_scenario, problem_from_scenario, scenario_from_dict
from pursuit_ocp.evaluation.tracking import tracking_deviation, turn_saturation_share
from pursuit_ocp.mission.loop import run_mission
from pursuit_ocp.model.problem import TurnLimit, turn_limit_of
from pursuit_ocp.model.solution import PlanResult, SolverStats, Trajectory
from pursuit_ocp.planning.initial import homotopy_guesses
from pursuit_ocp.planning.multistart import plan_direct
from pursuit_ocp.scenario.schema import scenario_schema
from pursuit_ocp.solvers.backends import get_transcription
from pursuit_ocp.solvers.newton import CondensedNewton
from pursuit_ocp.solvers.standstill import Grouping

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
EX2A = SCENARIOS / "ex2a-transverse.yaml"
N = 50
#: The robot's defaults: 300 deg/s and 3 m/s^2.
OMEGA, ACC = np.radians(300.0), 3.0


def ex2a_turning(weight: float = 0.1):
    """Ex. 2a with the turn term on, the robot at 1.5 m/s heading west: away from
    the target (north-east), so the limit shapes the first intervals."""
    data = problem_from_scenario(load_scenario(EX2A))
    return dataclasses.replace(
        data, turn=TurnLimit(OMEGA, ACC, weight), start_velocity=np.array([-1.5, 0.0])
    )


def solvers(turn: bool):
    newton, _ = get_transcription(1, N, solver="newton", turn=turn)
    ipopt, _ = get_transcription(1, N, solver="ipopt", turn=turn)
    return newton, ipopt


def test_off_is_the_papers_problem_bit_for_bit():
    """Off (and ``auto`` open loop): no turn term, the same built solvers as before; the
    paper's optimum at N = 50 (shared/MEASURED-FACTS.md: -1.711465)."""
    scenario = load_scenario(EX2A)
    assert (
        scenario.solver.turn_rate == "auto" and turn_limit_of(scenario, closed_loop=False) is None
    )
    off = dataclasses.replace(
        scenario, solver=dataclasses.replace(scenario.solver, turn_rate="off")
    )
    a, b = plan_direct(problem_from_scenario(scenario)), plan_direct(problem_from_scenario(off))
    assert a.cost == pytest.approx(-1.711465, abs=1e-6)
    assert a.cost == b.cost and np.array_equal(a.raw.X, b.raw.X)
    newton, _ = solvers(turn=False)
    assert newton._fns.band.shape[0] == 4  # the tridiagonal functions, untouched
    # A turn-built solver with weight 0 is the same problem: the term is exactly 0.
    data = problem_from_scenario(scenario)
    zero = dataclasses.replace(data, turn=TurnLimit(OMEGA, ACC, 0.0))
    with_term, _ = solvers(turn=True)
    again = with_term.solve(zero, a.raw.X)
    assert again.success and again.cost == pytest.approx(a.cost, rel=1e-12)
    np.testing.assert_allclose(again.X, a.raw.X, atol=1e-9)


def test_newton_and_ipopt_reach_the_same_optimum_with_the_limit_active():
    data = ex2a_turning()
    newton, ipopt = solvers(turn=True)
    guess = homotopy_guesses(data, N)[0]
    fast = newton.solve(data, guess.X)
    ref = ipopt.solve(data, guess.X, guess.V, guess.Theta)
    assert fast.success and ref.success, (fast.status, ref.status)
    assert fast.cost == pytest.approx(ref.cost, rel=1e-6)
    np.testing.assert_allclose(fast.X, ref.X, atol=1e-5)
    # The term is active: without it the plan leaves straight for the target.
    plain = plan_direct(dataclasses.replace(data, turn=None))
    assert np.abs(plain.raw.X - fast.X).max() > 0.05
    # Optimality, independently: the closed-form multipliers of the Newton path (turn
    # term included) are IPOPT's multipliers of the dynamics rows.
    np.testing.assert_allclose(fast.lam_dyn, ref.lam_dyn, atol=1e-4 * np.abs(ref.lam_dyn).max())


def test_condensed_gradient_vanishes_at_both_solutions_and_matches_finite_differences():
    data = ex2a_turning()
    newton, ipopt = solvers(turn=True)
    guess = homotopy_guesses(data, N)[0]
    fast = newton.solve(data, guess.X)
    ref = ipopt.solve(data, guess.X, guess.V, guess.Theta)
    # Stationarity of the condensed objective: at Newton's point and at IPOPT's (which
    # solved the lifted NLP, not this function).
    assert np.abs(newton.gradient(data, fast.X)).max() < 1e-7
    assert np.abs(newton.gradient(data, ref.X)).max() < 1e-4
    # The gradient (turn term included) against central differences of the objective.
    X = fast.X + 0.005 * np.random.default_rng(1).standard_normal(fast.X.shape)
    g = newton.gradient(data, X)
    assert newton.objective(data, X)[1] > 0  # inside the domain
    for i in (0, 1, 2, 3, 10, 41, 97):
        node, axis = 1 + i // 2, i % 2
        Xp, Xm = X.copy(), X.copy()
        Xp[axis, node] += 1e-6
        Xm[axis, node] -= 1e-6
        fd = (newton.objective(data, Xp)[0] - newton.objective(data, Xm)[0]) / 2e-6
        assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_planned_heading_rate_within_the_limit():
    """Where both speeds are >= 1 m/s, |dtheta| / h <= 1.16 omega_max: the limit's
    acceleration allowance sqrt(1 + (a / (omega v))^2) is 1.152 at 1 m/s (see
    PursuitProblem.turn_room); the speed change stays within a_max h."""
    data = ex2a_turning()
    plan = plan_direct(data, nodes=N)
    raw, h = plan.raw, (data.t_final - data.t0) / N
    V = np.concatenate([[1.5], raw.V])
    theta = np.unwrap(np.concatenate([[np.pi], raw.Theta]))
    rate = np.abs(np.diff(theta)) / h
    fast = (V[1:] >= 1.0) & (V[:-1] >= 1.0)
    assert fast[:3].all() and rate[0] > OMEGA  # the first intervals turn, at speed
    assert rate[fast].max() <= 1.16 * OMEGA
    assert np.abs(np.diff(V)).max() <= ACC * h * (1 + 1e-3)
    # The unconstrained plan turns at once: its first heading change is ~135 degrees.
    plain = plan_direct(dataclasses.replace(data, turn=None)).raw
    assert abs(np.pi - plain.Theta[0]) / h > 4 * OMEGA


def test_reduced_band_is_the_reduced_matrix():
    """Grouping.reduce_band of a block pentadiagonal H is E^T H E, formed densely."""
    rng = np.random.default_rng(0)
    n_nodes = 9
    n = 2 * n_nodes
    H = rng.standard_normal((n, n))
    H = H + H.T
    node = np.arange(n) // 2
    H[np.abs(np.subtract.outer(node, node)) > 2] = 0.0  # 2x2 blocks, two nodes apart at most
    band = np.zeros((6, n))
    for d in range(6):
        band[d, : n - d] = np.diag(H, -d)
    standing = np.array([False, True, False, True, True, False, False, False, True, False])
    groups = Grouping(standing)
    E = np.zeros((n, 2 * groups.n_groups))
    for node, g in enumerate(groups.group):
        if g >= 0:
            E[2 * node : 2 * node + 2, 2 * g : 2 * g + 2] = np.eye(2)
    dense = E.T @ H @ E
    got = groups.reduce_band(band)
    for d in range(6):
        np.testing.assert_allclose(got[d, : dense.shape[0] - d], np.diag(dense, -d), atol=1e-12)


def _plan(t, x, y):
    t = np.asarray(t, float)
    traj = Trajectory(
        t=t,
        x=np.asarray(x, float),
        y=np.asarray(y, float),
        v=np.zeros(t.size),
        theta=np.zeros(t.size),
    )
    stats = SolverStats(name="test", status="ok", iterations=0, solve_time_s=0.0, build_time_s=0.0)
    return PlanResult(
        success=True,
        status="ok",
        message="",
        method="direct",
        trajectory=traj,
        cost=0.0,
        stats=stats,
    )


def test_tracking_deviation_against_the_plan_in_force():
    """Two plans: x = t from t = 0, then y = 1 from t = 1. A path 0.1 m off the first
    plan until t = 1 and on the second after is 0.1 m off, then 0."""
    plans = [_plan([0, 2], [0, 2], [0, 0]), _plan([1, 2], [1, 2], [1, 1])]
    t = np.linspace(0, 2, 21)
    y = np.where(t < 1 - 1e-9, 0.1, 1.0)
    executed = Trajectory(
        t=t, x=t, y=y, v=np.ones(t.size), theta=np.zeros(t.size), piecewise_constant_controls=False
    )
    dev = tracking_deviation(executed, plans)
    np.testing.assert_allclose(dev[t < 1 - 1e-9], 0.1, atol=1e-12)
    np.testing.assert_allclose(dev[t >= 1 - 1e-9], 0.0, atol=1e-12)
    # Samples before the first plan are not counted.
    assert tracking_deviation(executed, plans[1:]).size == np.sum(t >= 1 - 1e-9)


def test_turn_saturation_share_of_a_scripted_sequence():
    """Commands every 0.1 s: saturated (either sign) for 3 of 10 steps, one just under."""
    w = [0.0, OMEGA, -OMEGA, 1.0, OMEGA * (1 - 1e-6), OMEGA, 0.0, 0.0, 0.0, 0.0]
    commands = np.column_stack([0.1 * np.arange(10), np.ones(10), w])
    assert turn_saturation_share(commands, OMEGA, 1.0) == pytest.approx(0.3)
    assert turn_saturation_share(commands[:0], OMEGA, 1.0) == 0.0


def test_closed_loop_follows_its_plans_better_with_the_turn_term():
    """ex2a-closed-loop (auto: on), against the same run with it off. Measured when
    written: tracking deviation RMS 0.100 m off, 0.026 m on; max 0.41 m, 0.078 m."""
    scenario = load_scenario(SCENARIOS / "ex2a-closed-loop.yaml")
    assert turn_limit_of(scenario, closed_loop=True) == TurnLimit(OMEGA, ACC, 0.1)
    off = dataclasses.replace(
        scenario, solver=dataclasses.replace(scenario.solver, turn_rate="off")
    )
    on_run, off_run = run_mission(scenario), run_mission(off)
    on, plain = on_run.metrics.to_dict(), off_run.metrics.to_dict()
    for key in ("tracking_deviation_rms", "tracking_deviation_max", "turn_saturation_share"):
        assert key in on and key in plain
    assert on_run.outcome == "ok"
    assert on["tracking_deviation_rms"] < 0.5 * plain["tracking_deviation_rms"]
    assert on["tracking_deviation_max"] < plain["tracking_deviation_max"]
    assert on["turn_saturation_share"] <= plain["turn_saturation_share"]


def test_a_gradient_that_rounds_above_the_tolerance_still_converges():
    """With the turn term the gradient at the optimum rounds at ~1e-11 here (in a warm
    replan of Ex. 3a closed loop it rounded at ~8e-8, above the default 1e-8): asked for
    less, Newton used to take its 80 steps at the optimum and report max_iter (then fail
    over). Two Newton decrements running below J's rounding now end it: the optimum of
    the default tolerance and IPOPT's, in the same number of steps."""
    data = ex2a_turning()
    newton, ipopt = solvers(turn=True)
    guess = homotopy_guesses(data, N)[0]
    tight = CondensedNewton(1, N, tolerance=1e-12, turn=True)
    fast, usual = tight.solve(data, guess.X), newton.solve(data, guess.X)
    ref = ipopt.solve(data, guess.X, guess.V, guess.Theta)
    assert ref.success and usual.success and fast.success, fast.status
    assert np.abs(tight.gradient(data, fast.X)).max() > tight.tolerance  # unreachable
    assert fast.iterations == usual.iterations < tight.max_iter
    np.testing.assert_allclose(fast.X, usual.X, atol=1e-12)
    assert fast.cost == pytest.approx(ref.cost, rel=1e-9)


BASE = {
    "name": "turns",
    "mission": {"t_int": 5.0},
    "pursuer": {"start": [3.0, 3.0], "v_max": 1.8},
    "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.8},
    "target": {"motion": {"type": "linear", "start": [7, 6], "velocity": [0, 0.2]}},
}


@pytest.mark.parametrize(
    "value, fragment",
    [("atuo", "did you mean"), (-1.0, "a finite number > 0"), (True, "'auto', 'off'")],
)
def test_bad_turn_rate_is_a_one_line_error(value, fragment):
    raw = copy.deepcopy(BASE)
    raw["solver"] = {"turn_rate": value}
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(raw)
    msg = str(info.value)
    assert "\n" not in msg and "solver.turn_rate" in msg and fragment in msg, msg


def test_turn_rate_number_and_weight_are_read_and_published():
    raw = copy.deepcopy(BASE)
    raw["solver"] = {"turn_rate": 2.5, "turn_weight": 0.3}
    scenario = scenario_from_dict(raw)
    assert turn_limit_of(scenario, closed_loop=False) == TurnLimit(2.5, ACC, 0.3)
    solver = scenario_schema()["properties"]["solver"]["properties"]
    assert solver["turn_rate"]["anyOf"][0]["enum"] == ["auto", "off"]
    assert solver["turn_weight"]["minimum"] == 0
