"""``pursuit-solve`` end to end: shipped scenarios, the JSON contract, exit codes."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from pursuit_ocp.cli.solve import main
from pursuit_ocp.scenario.loader import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
EXIT = {"ok": 0, "margin_violated": 1, "missed": 1, "solver_failed": 3}
ARRAYS = ("t", "x", "y", "v", "theta")


def check_contract(result: dict) -> None:
    """Assert that ``result`` has the contract-v1 shape (SCENARIO-SPEC section 3)."""
    assert result["contract"] == 1
    assert isinstance(result["scenario"], str)
    assert result["mode"] in ("open-loop", "shrinking")
    assert result["outcome"] in EXIT
    plan = result["plan"]
    lengths = {len(plan[k]) for k in ARRAYS}
    assert len(lengths) == 1 and lengths.pop() >= 3
    assert all(b > a for a, b in zip(plan["t"], plan["t"][1:]))
    assert plan["method"] in ("direct", "indirect")
    solver = plan["solver"]
    for key in ("name", "status", "iterations", "solve_time_s", "build_time_s"):
        assert key in solver
    m = result["metrics"]
    for key in (
        "rmste",
        "ce",
        "pv",
        "msm",
        "margin_violations",
        "final_miss",
        "intercepted",
        "t_intercept",
    ):
        assert key in m
    assert all(math.isfinite(v) for v in m["msm"].values())
    outcome = result["outcome"]
    if outcome == "ok":
        assert m["intercepted"] and not m["margin_violations"]
    elif outcome == "margin_violated":
        assert m["margin_violations"]
    elif outcome == "missed":
        assert not m["intercepted"] and not m["margin_violations"]
    if result["mode"] == "open-loop":
        assert result["executed"] is None
    else:
        assert len({len(result["executed"][k]) for k in ARRAYS}) == 1
        assert isinstance(result["replans"], list) and result["replans"]
    assert "cross_check" in result


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_runs_and_writes_contract_json(path, tmp_path, capsys):
    out = tmp_path / "r.json"
    code = main([str(path), "--json", str(out)])
    if load_scenario(path).robot.kind in ("udp", "ros"):  # flies an external robot only
        assert code == 2 and not out.exists()
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert "--robot" in line
        return
    result = json.loads(out.read_text())
    check_contract(result)
    assert code == EXIT[result["outcome"]]
    assert result["scenario"] == path.stem
    # The summary names the outcome.
    assert result["outcome"] in capsys.readouterr().out


def test_plot_is_written(tmp_path):
    out = tmp_path / "plan.png"
    assert main([str(ROOT / "scenarios" / "ex2a-transverse.yaml"), "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


BAD_CALLS = [
    (["missing.yaml"], "missing.yaml"),
    (["scenarios/ex2a-transverse.yaml", "--method", "newton"], "--method"),
    (["scenarios/ex2a-transverse.yaml", "--nodes", "1"], "--nodes"),
    (["scenarios/ex2a-transverse.yaml", "--json", "/nonexistent-dir/x.json"], "cannot write"),
    ([], "scenario"),
]


@pytest.mark.parametrize("argv,needle", BAD_CALLS)
def test_bad_calls_exit_2_with_one_line(argv, needle):
    proc = subprocess.run(
        [sys.executable, "-m", "pursuit_ocp", *argv],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_scenario_file_exits_2_naming_file_and_key(tmp_path):
    bad = tmp_path / "typo.yaml"
    text = (ROOT / "scenarios" / "ex2a-transverse.yaml").read_text()
    bad.write_text(text.replace("v_max:", "vmax:"))
    proc = subprocess.run(
        [sys.executable, "-m", "pursuit_ocp", str(bad)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert "typo.yaml" in line and "pursuer" in line and "vmax" in line


EX2A = (ROOT / "scenarios" / "ex2a-transverse.yaml").read_text()
BAD_FILES = {  # name: (file text, a word the one-line message must contain)
    "typo-top-level": (EX2A.replace("weights:", "weight:"), "weight"),
    "typo-obstacle-key": (EX2A.replace("    margin: 0.5", "    margine: 0.5"), "margine"),
    "string-for-number": (EX2A.replace("t_int: 5.0", "t_int: five"), "mission.t_int"),
    "bool-for-number": (EX2A.replace("v_max: 1.8", "v_max: true"), "pursuer.v_max"),
    "nan": (EX2A.replace("w_d: 0.2", "w_d: .nan"), "weights.w_d"),
    "infinite": (EX2A.replace("w_v: 1.0", "w_v: .inf"), "weights.w_v"),
    "vector-length": (EX2A.replace("start: [3.0, 3.0]", "start: [3.0]"), "pursuer.start"),
    "negative-margin": (EX2A.replace("margin: 0.5", "margin: -0.5"), "margin"),
    "bad-motion-type": (
        EX2A.replace("{type: linear, start: [7.0, 0.0]", "{type: spiral, start: [7.0, 0.0]"),
        "spiral",
    ),
    "velocity-and-speed": (
        EX2A.replace("velocity: [0.0, 0.2]", "velocity: [0.0, 0.2], speed: 1"),
        "target.motion",
    ),
    "unsorted-waypoints": (
        EX2A.replace(
            "{type: linear, start: [7.0, 6.0], velocity: [0.0, 0.2]}",
            "{type: waypoints, points: [[0, 7, 6], [3, 7, 7], [2, 7, 8]]}",
        ),
        "points",
    ),
    "empty-file": ("", "empty"),
    "not-yaml": ("name: [unclosed\n  mission: {", "line"),
    "top-level-list": ("- 1\n- 2\n", "mapping"),
    "start-inside-margin": (
        EX2A.replace("start: [3.0, 3.0]", "start: [7.0, 0.2]"),
        "pursuer.start",
    ),
    "target-out-of-reach": (EX2A.replace("v_max: 1.8", "v_max: 0.5"), "reach"),
    "duplicate-obstacle": (EX2A + EX2A[EX2A.index("  - name: crosser") :], "crosser"),
    "bad-name": (EX2A.replace("name: ex2a-transverse", "name: Ex 2a!"), "name"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_input_exits_2_with_one_clear_line(case, tmp_path, capsys):
    text, needle = BAD_FILES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    assert main([str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f"{case}.yaml" in err[0] and needle in err[0], err[0]


def test_method_both_certifies_the_plan_with_the_indirect_method(tmp_path):
    import numpy as np

    out = tmp_path / "both.json"
    assert (
        main(
            [str(ROOT / "scenarios" / "ex2b-head-on.yaml"), "--method", "both", "--json", str(out)]
        )
        == 0
    )
    result = json.loads(out.read_text())
    check_contract(result)
    cross = result["cross_check"]
    assert cross["indirect_status"] == "converged"
    assert cross["max_position_diff"] <= 1e-3 and cross["cost_rel_diff"] <= 1e-3
    # The N = 50 plan itself differs by its (second-order) discretisation error only.
    assert cross["plan_max_position_diff"] <= 5e-3
    ind = cross["indirect"]
    lam = np.hypot(ind["lambda1"], ind["lambda2"])
    v_law = np.maximum(0.0, 1.4 - 1.0 / lam)  # ex2b: v_max 1.4, w_v 1
    np.testing.assert_allclose(ind["v"], v_law, atol=1e-3)
