"""The shipped examples as package data: named as example:NAME, found from anywhere."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import pursuit_ocp as po
from pursuit_ocp.scenario.examples import EXAMPLES_DIR, example_names

ROOT = Path(__file__).resolve().parents[1]


def test_every_shipped_scenario_and_sweep_is_an_example():
    assert example_names("scenarios") == tuple(
        sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))
    )
    assert example_names("sweeps") == tuple(
        sorted(p.stem for p in (ROOT / "sweeps").glob("*.yaml"))
    )
    assert EXAMPLES_DIR.is_relative_to(Path(po.__file__).resolve().parent)  # in the package


def test_an_example_loads_as_its_file_does():
    by_name = po.load_scenario("example:ex2a-transverse")
    by_path = po.load_scenario(ROOT / "scenarios" / "ex2a-transverse.yaml")
    assert by_name.source.resolve() == by_path.source.resolve()
    assert po.plan(by_name).cost == po.plan(by_path).cost


def test_a_sweep_example_resolves_its_relative_base_inside_the_package():
    sweep = po.load_sweep("example:ex2a-weights")
    assert sweep.base.name == "ex2a-transverse" and len(sweep.points) == 4 * 3 * 4
    assert sweep.base_path.resolve().is_relative_to(EXAMPLES_DIR)


@pytest.mark.parametrize(
    "loader, name, meant",
    [
        (po.load_scenario, "ex2a-transvers", "ex2a-transverse"),
        (po.load_sweep, "ex2a-weight", "ex2a-weights"),
    ],
)
def test_an_unknown_example_is_one_line_with_the_closest_name(loader, name, meant):
    with pytest.raises(po.ScenarioError, match=f"did you mean example:{meant}\\?") as err:
        loader(f"example:{name}")
    assert "\n" not in str(err.value)


def _solve(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "pursuit_ocp", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def test_the_cli_lists_and_runs_examples_from_any_folder(tmp_path):
    listed = _solve("--list-examples", cwd=tmp_path)
    assert listed.returncode == 0 and listed.stdout.split() == list(example_names())
    run = _solve("example:ex2a-transverse", "--json", "out.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "out.json").exists()
    bad = _solve("example:nope", cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_version_flag_prints_the_package_version(tmp_path):
    out = _solve("--version", cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.strip() == f"pursuit-solve {po.__version__}"
