"""The direct planner against things that are known independently of it."""

import numpy as np
import pytest

from pursuit_ocp import plan, plan_cost, compute_metrics, problem_from_scenario, scenario_from_dict
from pursuit_ocp.planning.multistart import plan_direct

from pursuit_ocp.testing import exhaustive_guesses, random_scenario


def _free_scenario(w_d=0.0, t_int=6.0, v_max=1.5, target=(4.0, 3.0)):
    return scenario_from_dict(
        {
            "name": "free",
            "mission": {"t_int": t_int},
            "pursuer": {"start": [0.0, 0.0], "v_max": v_max},
            "weights": {"w_d": w_d, "w_v": 0.7, "w_b": 0.8},
            "target": {"motion": {"type": "static", "position": list(target)}},
        }
    )


def test_no_obstacles_no_tracking_is_the_straight_line_at_constant_speed():
    scenario = _free_scenario()
    result = plan(scenario)
    assert result.success
    traj = result.trajectory
    L, T, v_max, w_v = 5.0, 6.0, 1.5, 0.7
    # Jensen: with w_d = 0 the convex velocity term is smallest at constant speed.
    np.testing.assert_allclose(traj.v, L / T, rtol=1e-6)
    expected = -w_v * T * np.log(v_max - L / T)
    assert result.cost == pytest.approx(expected, rel=1e-4)
    # On the straight segment from start to target: cross product with the chord is zero.
    assert np.max(np.abs(traj.x * 3.0 - traj.y * 4.0)) < 1e-6
    assert plan_cost(traj.t, traj.x, traj.y, scenario) == pytest.approx(expected, rel=1e-6)


def test_tracking_weight_pulls_the_pursuer_ahead_of_constant_speed():
    # A static target and w_d > 0: the tracking term rewards arriving early,
    # so the optimal speed decreases along the route (still on the chord).
    result = plan(_free_scenario(w_d=0.5))
    v = result.trajectory.v
    assert result.success and v[0] > v[-2] + 0.05
    assert np.all(np.diff(v[:-1]) <= 1e-6)


@pytest.mark.parametrize("seed", range(6))
def test_random_scenarios_reach_keep_margins_and_find_the_best_optimum(seed):
    rng = np.random.default_rng(1000 + seed)
    scenario = random_scenario(rng)
    nodes = scenario.solver.nodes
    result = plan(scenario)
    assert result.success, result.message
    traj = result.trajectory
    metrics = compute_metrics(traj, scenario)
    assert metrics.final_miss <= 1e-3
    assert not metrics.margin_violations, metrics.msm
    cost = plan_cost(traj.t, traj.x, traj.y, scenario)
    # The same problem from 40 random guesses the planner has never seen.
    data = problem_from_scenario(scenario)
    exhaustive = plan_direct(
        data, nodes=nodes, initial_guesses=tuple(exhaustive_guesses(data, nodes, 40, rng))
    )
    best = min(exhaustive.stats.local_optima_costs + result.stats.local_optima_costs)
    assert cost <= best + 0.005 * max(abs(best), 1.0), (cost, best)
    # The midpoint-rule cost the solver reports agrees with the dense quadrature.
    assert result.cost == pytest.approx(cost, rel=2e-3, abs=2e-3)
