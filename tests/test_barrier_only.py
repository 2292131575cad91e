"""solver.margin_constraints: barrier-only (issue 17) drops the node margin bounds in both
back ends; on Ex. 2a both reach the same optimum."""

import copy
from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.planning.plan import plan
from pursuit_ocp.scenario.loader import scenario_from_dict
from pursuit_ocp.scenario.yaml_io import read_yaml
from pursuit_ocp.solvers.transcription import DirectTranscription

EX2A = Path(__file__).resolve().parents[1] / "scenarios" / "ex2a-transverse.yaml"


def _ex2a(**solver):
    data = copy.deepcopy(read_yaml(EX2A, "a scenario"))
    data.setdefault("solver", {}).update(solver)
    return scenario_from_dict(data)


def test_barrier_only_gives_the_same_optimum_on_both_back_ends():
    newton = plan(_ex2a(margin_constraints="barrier-only", backend="newton"))
    ipopt = plan(_ex2a(margin_constraints="barrier-only", backend="ipopt"))
    assert newton.success and ipopt.success
    assert newton.stats.name == "newton" and ipopt.stats.name == "ipopt"
    assert newton.cost == pytest.approx(ipopt.cost, abs=1e-6)
    for key in ("x", "y"):
        a, b = getattr(newton.trajectory, key), getattr(ipopt.trajectory, key)
        assert np.max(np.abs(a - b)) < 1e-6
    hard = plan(_ex2a())
    assert hard.cost == pytest.approx(newton.cost, abs=1e-6)  # no node bound is active here


def _post(mode):
    """A post of margin 0.4 m straight on a 4-interval route: its midpoints are 0.5 m from
    the post (outside the margin), the middle node is on it."""
    return scenario_from_dict(
        {
            "name": "node-gap",
            "mission": {"t_int": 4.0},
            "pursuer": {"start": [0, 0], "v_max": 2.0},
            "weights": {"w_d": 0.0, "w_v": 1.0, "w_b": 0.01},
            "target": {"motion": {"type": "static", "position": [4, 0]}},
            "obstacles": [
                {"name": "post", "margin": 0.4, "motion": {"type": "static", "position": [2, 0]}}
            ],
            "solver": {"nodes": 4, "margin_constraints": mode},
        }
    )


def test_barrier_only_leaves_the_node_margins_unbounded():
    # the barrier acts at interval midpoints only: without the node bounds the middle node
    # stays on the post (the cheapest path is straight), with them it is pushed to the margin
    clearance = {}
    for mode in ("hard", "barrier-only"):
        result = plan(_post(mode))
        assert result.success
        traj = result.trajectory
        clearance[mode] = float(np.min(np.hypot(traj.x - 2.0, traj.y)))
    assert clearance["hard"] == pytest.approx(0.4, abs=1e-3)
    assert clearance["barrier-only"] < 0.05
    hard, soft = DirectTranscription(1, 6), DirectTranscription(1, 6, hard_margins=False)
    assert soft.n_constraints == hard.n_constraints  # the same rows: fatrop's layout stays


def test_an_unknown_margin_mode_is_bad_input():
    with pytest.raises(ScenarioError, match="solver.margin_constraints"):
        _ex2a(margin_constraints="soft")
