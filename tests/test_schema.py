"""Tests of the scenario JSON Schema (pursuit_ocp.scenario.schema, ``pursuit-solve --schema``):
valid for draft 2020-12, accepts every shipped file, rejects what the loader rejects."""

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from jsonschema import Draft202012Validator

from pursuit_ocp.cli.solve import main
from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.scenario import registry
from pursuit_ocp.scenario.laws import LAWS
from pursuit_ocp.scenario.loader import scenario_from_dict
from pursuit_ocp.scenario.schema import SCHEMA_ID, scenario_schema

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").glob("*.yaml")) + sorted(
    (ROOT / "sweeps" / "bases").glob("*.yaml")
)

BASE = {
    "name": "schema-base",
    "mission": {"t_int": 5.0, "intercept_radius": 0.3},
    "pursuer": {"start": [3.0, 3.0], "heading_deg": 90, "v_max": 1.8},
    "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.8},
    "target": {"motion": {"type": "linear", "start": [7, 6], "velocity": [0, 0.2]}},
    "obstacles": [
        {"name": "post", "margin": 0.4, "motion": {"type": "static", "position": [0, 0]}}
    ],
}


@pytest.fixture(scope="module")
def validator():
    return Draft202012Validator(scenario_schema())


def test_schema_is_a_valid_draft_2020_12_schema():
    schema = scenario_schema()
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"] == SCHEMA_ID and schema["title"] and schema["description"]
    assert json.loads(json.dumps(schema)) == schema


def test_enums_are_the_registered_names_and_the_motion_types():
    props = scenario_schema()["properties"]
    for section, key in (
        ("solver", "backend"),
        ("solver", "method"),
        ("controller", "mode"),
        ("robot", "kind"),
    ):
        enum = props[section]["properties"][key]["enum"]
        assert enum == list(registry.choices(f"{section}.{key}"))
    motion = scenario_schema()["$defs"]["motion"]
    assert motion["properties"]["type"]["enum"] == list(LAWS)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_scenario_and_sweep_base_is_valid(path, validator):
    errors = [
        f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
        for e in validator.iter_errors(yaml.safe_load(path.read_text(encoding="utf-8")))
    ]
    assert not errors, errors


def test_the_base_is_valid_for_loader_and_schema(validator):
    scenario_from_dict(copy.deepcopy(BASE))
    assert validator.is_valid(BASE)


DELETE = object()


def _with(*keys_and_value):
    """A copy of BASE with one value set (a value of DELETE removes the key)."""
    *keys, value = keys_and_value
    data = copy.deepcopy(BASE)
    node = data
    for key in keys[:-1]:
        node = node[key]
    if value is DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data


PHASES = {"type": "phases", "start": [7, 6]}
BAD = [
    ("unknown-key", _with("mision", {"t_int": 5.0})),
    ("unknown-section-key", _with("weights", "wb", 1.0)),
    ("wrong-type", _with("mission", "t_int", "fast")),
    ("bool-for-number", _with("mission", "t_int", True)),
    ("negative-number", _with("obstacles", 0, "margin", -0.5)),
    ("zero-for-positive", _with("pursuer", "v_max", 0)),
    ("integer-too-small", _with("solver", {"nodes": 2})),
    ("bad-backend", _with("solver", {"backend": "foo"})),
    ("bad-margin-constraints", _with("solver", {"margin_constraints": "soft"})),
    ("bad-controller-mode", _with("controller", {"mode": "closed"})),
    ("bad-robot-kind", _with("robot", {"kind": "drone"})),
    ("missing-required-section", _with("weights", DELETE)),
    ("missing-required-key", _with("obstacles", 0, "motion", DELETE)),
    ("bad-name", _with("name", "Schema Base")),
    ("vector-length-3", _with("pursuer", "start", [1, 2, 3])),
    ("unknown-motion-type", _with("target", "motion", {"type": "circle", "start": [7, 6]})),
    ("motion-without-type", _with("target", "motion", {"start": [7, 6], "velocity": [0, 0]})),
    (
        "extra-key-in-motion-law",
        _with("target", "motion", {"type": "static", "position": [7, 7], "velocity": [0, 0]}),
    ),
    (
        "arc-missing-turn-rate",
        _with(
            "target", "motion", {"type": "arc", "start": [7, 6], "speed": 0.2, "heading_deg": 90}
        ),
    ),
    (
        "velocity-and-speed",
        _with(
            "target",
            "motion",
            {
                "type": "linear",
                "start": [7, 6],
                "velocity": [0, 0.2],
                "speed": 0.2,
                "heading_deg": 90,
            },
        ),
    ),
    ("no-velocity", _with("target", "motion", {"type": "linear", "start": [7, 6]})),
    (
        "segment-with-start",
        _with(
            "target",
            "motion",
            {
                **PHASES,
                "segments": [
                    {
                        "duration": 1,
                        "motion": {"type": "linear", "start": [0, 0], "velocity": [0, 0.2]},
                    }
                ],
            },
        ),
    ),
    (
        "phases-nested",
        _with(
            "target",
            "motion",
            {
                **PHASES,
                "segments": [
                    {
                        "duration": 1,
                        "motion": {
                            **PHASES,
                            "segments": [{"duration": 1, "motion": {"type": "static"}}],
                        },
                    }
                ],
            },
        ),
    ),
    ("phases-empty", _with("target", "motion", {**PHASES, "segments": []})),
    ("obstacles-not-list", _with("obstacles", {"name": "x"})),
    ("shape-two-points", _with("obstacles", 0, "shape", {"polygon": [[0, 0], [1, 0]]})),
    ("shape-two-kinds", _with("obstacles", 0, "shape", {"box": [1, 1], "ellipse": [1, 1]})),
    ("shape-no-kind", _with("obstacles", 0, "shape", {"orientation": "heading"})),
    ("shape-bad-orientation", _with("obstacles", 0, "shape", {"box": [1, 1], "orientation": "up"})),
    ("shape-zero-side", _with("obstacles", 0, "shape", {"box": [1, 0]})),
    (
        "radius-and-shape",
        _with(
            "obstacles", 0, {**BASE["obstacles"][0], "radius": 0.2, "shape": {"box": [0.2, 0.2]}}
        ),
    ),
    (
        "margin-and-clearance",
        _with(
            "obstacles", 0, {**BASE["obstacles"][0], "clearance": 0.1, "shape": {"box": [0.2, 0.2]}}
        ),
    ),
    (
        "clearance-without-shape",
        _with("obstacles", 0, {"name": "post", "clearance": 0.1, "motion": {"type": "static"}}),
    ),
    ("no-margin-nor-clearance", _with("obstacles", 0, "margin", DELETE)),
    (
        "roi-two-kinds",
        _with(
            "controller",
            {"region_of_interest": {"radius": 2.0, "polygon": [[0, 0], [1, 0], [0, 1]]}},
        ),
    ),
    ("roi-zero-radius", _with("controller", {"region_of_interest": {"radius": 0}})),
    ("roi-two-points", _with("controller", {"region_of_interest": {"polygon": [[0, 0], [1, 0]]}})),
]


@pytest.mark.parametrize("data", [case[1] for case in BAD], ids=[case[0] for case in BAD])
def test_bad_input_is_rejected_by_loader_and_schema(data, validator):
    with pytest.raises(ScenarioError):
        scenario_from_dict(copy.deepcopy(data))
    assert not validator.is_valid(data)


def test_schema_flag_prints_the_schema(capsys):
    assert main(["--schema"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out) == scenario_schema()
    assert out == json.dumps(scenario_schema(), indent=2) + "\n"


def test_no_scenario_and_no_schema_is_a_one_line_usage_error():
    proc = subprocess.run(
        [sys.executable, "-m", "pursuit_ocp"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == (
        "pursuit-solve: error: the following arguments are required: scenario (see --help)\n"
    )
