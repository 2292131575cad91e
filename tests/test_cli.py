"""``pursuit-solve`` end to end: shipped scenarios, the JSON contract, exit codes."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from pursuit_ocp.cli import main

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
    for key in ("rmste", "ce", "pv", "msm", "margin_violations", "final_miss",
                "intercepted", "t_intercept"):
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
    proc = subprocess.run([sys.executable, "-m", "pursuit_ocp", *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_scenario_file_exits_2_naming_file_and_key(tmp_path):
    bad = tmp_path / "typo.yaml"
    text = (ROOT / "scenarios" / "ex2a-transverse.yaml").read_text()
    bad.write_text(text.replace("v_max:", "vmax:"))
    proc = subprocess.run([sys.executable, "-m", "pursuit_ocp", str(bad)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    line, = proc.stderr.strip().splitlines()
    assert "typo.yaml" in line and "pursuer" in line and "vmax" in line
