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


def test_barrier_only_leaves_the_node_margins_unbounded():
    hard = DirectTranscription(1, 6)
    soft = DirectTranscription(1, 6, hard_margins=False)
    assert soft.n_constraints == hard.n_constraints  # the same rows: fatrop's layout stays
    assert soft.hard_margins is False and hard.hard_margins is True


def test_an_unknown_margin_mode_is_bad_input():
    with pytest.raises(ScenarioError, match="solver.margin_constraints"):
        _ex2a(margin_constraints="soft")
