"""The public library API, used only through ``pursuit_ocp``'s ``__all__`` names."""

import json
from pathlib import Path

import numpy as np
import pytest

import pursuit_ocp as po

ROOT = Path(__file__).resolve().parents[1]


def test_all_names_exist_and_are_documented():
    for name in po.__all__:
        obj = getattr(po, name)
        assert obj.__doc__ and obj.__doc__.strip(), name


def test_load_plan_sample_metrics_and_json(tmp_path):
    scenario = po.load_scenario(ROOT / "scenarios" / "ex2a-transverse.yaml")
    result = po.plan(scenario)
    assert isinstance(result, po.PlanResult) and result.success
    # MEASURED-FACTS: optimal cost -1.711465 at N = 50 for this problem.
    assert result.cost == pytest.approx(-1.711465, abs=1e-5)
    s = result.sample([0.0, scenario.mission.t_int])
    np.testing.assert_allclose([s["x"][0], s["y"][0]], scenario.pursuer.start, atol=1e-9)
    np.testing.assert_allclose(
        [s["x"][1], s["y"][1]], scenario.target.motion.position(scenario.mission.t_int), atol=1e-6
    )
    metrics = po.compute_metrics(result.trajectory, scenario)
    assert metrics.msm["crosser"] > scenario.obstacles[0].margin
    out = po.write_result_json(po.result_to_dict(scenario, result, metrics), tmp_path / "r.json")
    data = json.loads(out.read_text())
    assert data["outcome"] == po.outcome_of(result, metrics) == "ok"


def test_scenario_built_in_code_and_problem_with_own_predictions():
    scenario = po.scenario_from_dict(
        {
            "name": "in-code",
            "mission": {"t_int": 4.0},
            "pursuer": {"start": [0, 0], "v_max": 2.0},
            "weights": {"w_d": 0.3, "w_v": 1.0, "w_b": 0.5},
            "target": {"motion": {"type": "linear", "start": [3, 0], "velocity": [0, 0.3]}},
            "obstacles": [
                {
                    "name": "post",
                    "margin": 0.4,
                    "motion": {"type": "static", "position": [1.5, 0.4]},
                }
            ],
        }
    )
    assert scenario.obstacles[0].w_b == 0.5
    # Another planner's predictions: the same problem with a hand-made target law.
    base = po.problem_from_scenario(scenario)
    predicted = po.Linear(start=(3.0, 0.0), velocity=(0.0, 0.25))
    data = po.ProblemData(**{**base.__dict__, "target": predicted.position})
    result = po.plan_direct(data, nodes=40)
    assert result.success
    np.testing.assert_allclose(result.trajectory.positions[-1], predicted.position(4.0), atol=1e-6)
    with pytest.raises(po.ScenarioError, match="pursuer.start"):
        po.scenario_from_dict({**scenario_dict_with_start([1.5, 0.5])})


def scenario_dict_with_start(start):
    return {
        "name": "inside",
        "mission": {"t_int": 4.0},
        "pursuer": {"start": start, "v_max": 2.0},
        "weights": {"w_d": 0.3, "w_v": 1.0, "w_b": 0.5},
        "target": {"motion": {"type": "static", "position": [3, 0]}},
        "obstacles": [
            {"name": "post", "margin": 0.4, "motion": {"type": "static", "position": [1.5, 0.4]}}
        ],
    }
