"""Tests of the region of interest (controller.region_of_interest, issue 17): an obstacle
from outside the sensing range enters the plan when first seen; a region covering the whole
workspace changes nothing."""

import copy
import re
from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp.app import run_scenario
from pursuit_ocp.evaluation.metrics import compute_metrics
from pursuit_ocp.model.solution import Trajectory
from pursuit_ocp.scenario.loader import load_scenario, scenario_from_dict
from pursuit_ocp.scenario.yaml_io import read_yaml

ROOT = Path(__file__).resolve().parents[1]

#: An intruder that crosses the straight route at t = 3 s, 5.6 m away at the start.
INTRUDER = {
    "name": "roi-intruder",
    "mission": {"t_int": 6.0},
    "pursuer": {"start": [0.0, 0.0], "v_max": 1.8, "radius": 0.2},
    "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.3},
    "target": {"motion": {"type": "linear", "start": [6.0, 0.0], "velocity": [0.0, 0.1]}},
    "obstacles": [
        {
            "name": "intruder",
            "radius": 0.2,
            "margin": 0.6,
            "motion": {"type": "linear", "start": [4.3, 3.6], "speed": 1.2, "heading_deg": -90},
        }
    ],
    "controller": {"mode": "shrinking", "region_of_interest": {"radius": 4.5}},
}
WORLD = {"polygon": [[-100, -100], [100, -100], [100, 100], [-100, 100]]}


def _plan_of(entry):
    p = {k: np.asarray(entry["plan"][k], dtype=float) for k in ("t", "x", "y", "v", "theta")}
    return Trajectory(**p, piecewise_constant_controls=True)


def test_an_obstacle_from_outside_the_range_is_ignored_until_seen_and_avoided_after():
    scenario = scenario_from_dict(copy.deepcopy(INTRUDER))
    out = run_scenario(scenario).to_dict()
    first, margin = out["replans"][0], 0.6
    assert first["margins"] == {}  # the first plan does not account for it
    assert compute_metrics(_plan_of(first), scenario).msm["intruder"] < margin  # ... and hits
    later = [r for r in out["replans"] if "intruder" in r["margins"]]
    assert later and later[0]["t"] > 0
    entered = [e for e in out["log"] if e["kind"] == "roi-enter" and e["name"] == "intruder"]
    assert len(entered) == 1
    seen_at = entered[0]["t"]
    assert 0 < seen_at <= later[0]["t"]
    assert out["outcome"] == "ok" and out["metrics"]["msm"]["intruder"] >= margin


def _untimed(value):
    if isinstance(value, dict):
        return {
            k: _untimed(v)
            for k, v in value.items()
            if not (k.endswith("_time_s") or k.startswith("replan_time_"))
        }
    if isinstance(value, list):
        return [_untimed(v) for v in value]
    if isinstance(value, str):
        return re.sub(r"\d+ ms", "<ms>", value)
    return value


@pytest.mark.parametrize("base", ["intruder", "ex3a-closed-loop-18"])
def test_a_region_covering_the_workspace_reproduces_no_region(base):
    data = (
        copy.deepcopy(INTRUDER)
        if base == "intruder"
        else read_yaml(ROOT / "scenarios" / f"{base}.yaml", "a scenario", "a mapping")
    )
    data["controller"].pop("region_of_interest", None)
    plain = run_scenario(scenario_from_dict(copy.deepcopy(data))).to_dict()
    data["controller"]["region_of_interest"] = WORLD
    world = run_scenario(scenario_from_dict(data)).to_dict()
    assert _untimed(world) == _untimed(plain)
    if base != "intruder":
        assert (
            load_scenario(ROOT / "scenarios" / f"{base}.yaml").controller.region_of_interest is None
        )
