"""Tests of pursuit_ocp.scenario.loader: bad input is one clear ScenarioError; good input
becomes the right dataclasses and motion laws."""

import copy
import math
import pickle

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from pursuit_ocp.scenario.config import Scenario
from pursuit_ocp import ScenarioError, check_feasible, load_scenario, scenario_from_dict
from pursuit_ocp.scenario.motion import Arc, Linear, Phases, Static, Waypoints

BASE = {
    "name": "example-2a-transverse",
    "description": "paper example 2a",
    "mission": {"t_int": 5.0, "intercept_radius": 0.3},
    "pursuer": {"start": [3.0, 3.0], "heading_deg": 90, "v_max": 1.8, "radius": 0.22},
    "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.8},
    "target": {"radius": 0.1, "motion": {"type": "linear", "start": [7, 6], "velocity": [0, 0.2]}},
    "obstacles": [
        {
            "name": "crosser",
            "radius": 0.2,
            "margin": 0.5,
            "motion": {"type": "linear", "start": [7, 0], "speed": 2, "heading_deg": 135},
        },
        {
            "name": "post",
            "margin": 0.4,
            "w_b": 1.5,
            "motion": {"type": "static", "position": [0, 0]},
        },
    ],
}


def base():
    return copy.deepcopy(BASE)


def write(tmp_path, text, name="scn.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def expect_error(path, key_path, *fragments):
    """load_scenario(path) raises a one-line ScenarioError naming file and key path."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    msg = str(err)
    assert "\n" not in msg and str(path) in msg, msg
    assert err.source == str(path) and err.key_path == key_path, msg
    if key_path:
        assert f"{path}: {key_path}: " in msg, msg
    for fragment in fragments:
        assert fragment in msg, msg
    return err


# ------------------------------------------------------- bad data, via a YAML file
def _set(*keys_and_value):
    *keys, value = keys_and_value

    def mutate(d):
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value

    return mutate


def _delete(*keys):
    def mutate(d):
        for k in keys[:-1]:
            d = d[k]
        del d[keys[-1]]

    return mutate


def _rename(section, old, new):
    def mutate(d):
        sec = d if section is None else d[section]
        sec[new] = sec.pop(old)

    return mutate


def _obstacle(i, key, value):
    return lambda d: d["obstacles"][i].__setitem__(key, value)


def _target_motion(motion):
    return _set("target", "motion", motion)


def _phases(*segments):
    return {"type": "phases", "start": [7, 6], "segments": list(segments)}


BAD_DATA = [
    # (id, mutation, expected key path, fragment of the message)
    ("top-level-typo", _rename(None, "mission", "mision"), "mision", "did you mean 'mission'"),
    (
        "obstacle-key-typo",
        lambda d: d["obstacles"][0].__setitem__("margn", d["obstacles"][0].pop("margin")),
        "obstacles[0].margn",
        "did you mean 'margin'",
    ),
    ("section-key-typo", _rename("weights", "w_b", "wb"), "weights.wb", "allowed: w_d, w_v, w_b"),
    (
        "string-for-number",
        lambda d: d["obstacles"][1].__setitem__(
            "motion",
            {"type": "arc", "start": [0, 0], "speed": "fast", "heading_deg": 0, "turn_rate_deg": 5},
        ),
        "obstacles[1].motion.speed",
        "expected a finite number >= 0, got 'fast'",
    ),
    ("numeric-string", _set("mission", "t_int", "1e3"), "mission.t_int", "write 1.0e3"),
    ("bool-for-number", _set("mission", "t_int", True), "mission.t_int", "boolean"),
    ("bool-for-integer", _set("solver", {"nodes": True}), "solver.nodes", "an integer >= 4"),
    ("float-for-integer", _set("solver", {"nodes": 50.5}), "solver.nodes", "an integer"),
    ("too-few-nodes", _set("solver", {"nodes": 2}), "solver.nodes", ">= 4"),
    ("nan", _set("pursuer", "v_max", float("nan")), "pursuer.v_max", "finite"),
    ("inf", _set("weights", "w_d", float("inf")), "weights.w_d", "finite"),
    ("inf-in-vector", _set("pursuer", "start", [0.0, float("-inf")]), "pursuer.start", "finite"),
    ("vector-length-3", _set("pursuer", "start", [1, 2, 3]), "pursuer.start", "list of 2"),
    ("vector-not-list", _set("pursuer", "start", 3.0), "pursuer.start", "[x, y]"),
    (
        "waypoints-unsorted",
        _target_motion({"type": "waypoints", "points": [[0, 7, 7], [2, 7, 7], [1, 7, 7]]}),
        "target.motion.points[2]",
        "strictly increasing",
    ),
    (
        "waypoints-repeated-t",
        _target_motion({"type": "waypoints", "points": [[0, 7, 7], [1, 7, 7], [1, 7, 8]]}),
        "target.motion.points[2]",
        "strictly increasing",
    ),
    (
        "waypoints-first-t",
        _target_motion({"type": "waypoints", "points": [[0.5, 7, 7], [2, 7, 7]]}),
        "target.motion.points[0]",
        "t = 0",
    ),
    (
        "waypoints-empty",
        _target_motion({"type": "waypoints", "points": []}),
        "target.motion.points",
        "non-empty",
    ),
    (
        "waypoint-short",
        _target_motion({"type": "waypoints", "points": [[0, 7]]}),
        "target.motion.points[0]",
        "[t, x, y]",
    ),
    (
        "bad-motion-type",
        _target_motion({"type": "circle", "start": [7, 6]}),
        "target.motion.type",
        "'static', 'linear', 'arc', 'waypoints', 'phases'",
    ),
    (
        "motion-without-type",
        _target_motion({"start": [7, 6], "velocity": [0, 0]}),
        "target.motion.type",
        "missing",
    ),
    (
        "motion-unknown-key",
        _target_motion({"type": "static", "position": [7, 7], "velocity": [0, 0]}),
        "target.motion.velocity",
        "unknown key",
    ),
    (
        "velocity-and-speed",
        _target_motion(
            {
                "type": "linear",
                "start": [7, 6],
                "velocity": [0, 0.2],
                "speed": 0.2,
                "heading_deg": 90,
            }
        ),
        "target.motion.speed",
        "not both",
    ),
    (
        "speed-without-heading",
        _target_motion({"type": "linear", "start": [7, 6], "speed": 0.2}),
        "target.motion.heading_deg",
        "'speed' needs 'heading_deg'",
    ),
    (
        "no-velocity",
        _target_motion({"type": "linear", "start": [7, 6]}),
        "target.motion.velocity",
        "missing",
    ),
    (
        "heading-with-velocity",
        _target_motion(
            {"type": "linear", "start": [7, 6], "velocity": [0, 0.2], "heading_deg": 90}
        ),
        "target.motion.heading_deg",
        "goes with 'speed'",
    ),
    (
        "scalar-acceleration-at-rest",
        _target_motion(
            {"type": "linear", "start": [7, 6], "velocity": [0, 0], "acceleration": 0.1}
        ),
        "target.motion.acceleration",
        "needs a direction",
    ),
    (
        "bad-acceleration",
        _target_motion(
            {"type": "linear", "start": [7, 6], "velocity": [0, 0.2], "acceleration": "up"}
        ),
        "target.motion.acceleration",
        "[ax, ay]",
    ),
    (
        "arc-missing-turn-rate",
        _target_motion({"type": "arc", "start": [7, 6], "speed": 0.2, "heading_deg": 90}),
        "target.motion.turn_rate_deg",
        "missing required key",
    ),
    (
        "phases-segment-with-start",
        _target_motion(
            _phases(
                {"duration": 1, "motion": {"type": "linear", "start": [0, 0], "velocity": [0, 0.2]}}
            )
        ),
        "target.motion.segments[0].motion.start",
        "remove 'start'",
    ),
    (
        "phases-segment-with-position",
        _target_motion(
            _phases(
                {"duration": 1, "motion": {"type": "static"}},
                {"duration": 1, "motion": {"type": "static", "position": [0, 0]}},
            )
        ),
        "target.motion.segments[1].motion.position",
        "previous one ended",
    ),
    (
        "phases-nested",
        _target_motion(_phases({"duration": 1, "motion": _phases()})),
        "target.motion.segments[0].motion.type",
        "nested",
    ),
    ("phases-empty", _target_motion(_phases()), "target.motion.segments", "non-empty"),
    (
        "phases-zero-duration",
        _target_motion(_phases({"duration": 0, "motion": {"type": "static"}})),
        "target.motion.segments[0].duration",
        "> 0",
    ),
    (
        "phases-waypoints-not-relative",
        _target_motion(
            _phases(
                {"duration": 2, "motion": {"type": "waypoints", "points": [[0, 7, 6], [2, 7, 7]]}}
            )
        ),
        "target.motion.segments[0].motion.points[0]",
        "[0, 0, 0]",
    ),
    (
        "duplicate-obstacle-names",
        _obstacle(1, "name", "crosser"),
        "obstacles[1].name",
        "duplicate obstacle name 'crosser'",
    ),
    ("negative-margin", _obstacle(0, "margin", -0.5), "obstacles[0].margin", "> 0"),
    ("zero-margin", _obstacle(0, "margin", 0), "obstacles[0].margin", "> 0"),
    ("negative-radius", _obstacle(1, "radius", -0.1), "obstacles[1].radius", ">= 0"),
    ("negative-w_b", _obstacle(1, "w_b", -1), "obstacles[1].w_b", ">= 0"),
    (
        "obstacle-missing-motion",
        _delete("obstacles", 0, "motion"),
        "obstacles[0].motion",
        "missing",
    ),
    ("obstacles-not-list", _set("obstacles", {"name": "x"}), "obstacles", "a list"),
    ("obstacle-not-mapping", _set("obstacles", ["crosser"]), "obstacles[0]", "a mapping"),
    ("bad-name", _set("name", "Example 2A"), "name", "[a-z0-9_-]+"),
    ("missing-name", _delete("name"), "name", "missing"),
    ("section-not-mapping", _set("weights", 5), "weights", "a mapping"),
    ("missing-section", _delete("weights"), "weights", "missing"),
    ("zero-t_int", _set("mission", "t_int", 0), "mission.t_int", "> 0"),
    ("zero-v_max", _set("pursuer", "v_max", 0.0), "pursuer.v_max", "> 0"),
    ("zero-w_v", _set("weights", "w_v", 0), "weights.w_v", "> 0"),
    ("negative-w_d", _set("weights", "w_d", -0.1), "weights.w_d", ">= 0"),
    (
        "zero-intercept-radius",
        _set("mission", "intercept_radius", 0),
        "mission.intercept_radius",
        "> 0",
    ),
    ("null-value", _set("pursuer", "heading_deg", None), "pursuer.heading_deg", "got null"),
    (
        "bad-solver-method",
        _set("solver", {"method": "dirct"}),
        "solver.method",
        "did you mean 'direct'",
    ),
    (
        "bad-controller-mode",
        _set("controller", {"mode": "closed"}),
        "controller.mode",
        "'shrinking'",
    ),
    (
        "bad-intent-method",
        _set("controller", {"intent": {"method": "spline"}}),
        "controller.intent.method",
        "'neville'",
    ),
    (
        "intent-window-le-degree",
        _set("controller", {"intent": {"method": "neville", "degree": 3, "window": 3}}),
        "controller.intent.window",
        "window > degree",
    ),
    (
        "negative-replan-period",
        _set("controller", {"replan_period": -1}),
        "controller.replan_period",
        "> 0",
    ),
    ("negative-seed", _set("robot", {"seed": -1}), "robot.seed", ">= 0"),
    ("bad-robot-kind", _set("robot", {"kind": "drone"}), "robot.kind", "'unicycle'"),
    (
        "start-inside-margin",
        _obstacle(1, "motion", {"type": "static", "position": [3.2, 3.2]}),
        "pursuer.start",
        "inside the margin of obstacle 'post'",
    ),
    (
        "target-inside-margin-at-T",
        _obstacle(1, "motion", {"type": "static", "position": [7.1, 7.0]}),
        "obstacles[1].margin",
        "target at T_int",
    ),
    (
        "target-overflows",
        _set(
            "target",
            "motion",
            {
                "type": "linear",
                "start": [7, 6],
                "velocity": [1e308, 0],
                "acceleration": [-1e308, 0],
            },
        ),
        "target.motion",
        "not a finite number",
    ),
    (
        "obstacle-overflows",
        _obstacle(1, "motion", {"type": "linear", "start": [0, 0], "velocity": [1e308, 1e308]}),
        "obstacles[1].motion",
        "not a finite number",
    ),
    (
        "target-out-of-reach",
        _set("pursuer", "v_max", 1.0),
        "target.motion",
        "target out of reach: needs 1.13 m/s average",
    ),
]


@pytest.mark.parametrize(
    "mutate, key_path, fragment", [c[1:] for c in BAD_DATA], ids=[c[0] for c in BAD_DATA]
)
def test_bad_data_in_file(tmp_path, mutate, key_path, fragment):
    data = base()
    mutate(data)
    path = write(tmp_path, yaml.safe_dump(data, sort_keys=False))
    expect_error(path, key_path, fragment)


# ------------------------------------------------------- bad files
def test_missing_file(tmp_path):
    expect_error(tmp_path / "nope.yaml", "", "no such file")


def test_directory(tmp_path):
    expect_error(tmp_path, "", "directory")


def test_empty_file(tmp_path):
    expect_error(write(tmp_path, ""), "", "empty")
    expect_error(write(tmp_path, "# only a comment\n", "c.yaml"), "", "empty")


def test_yaml_syntax_error_gives_line_and_column(tmp_path):
    path = write(tmp_path, "name: x\nmission: {t_int: 5\npursuer: [\n")
    expect_error(path, "", "not valid YAML at line", "column")


def test_non_yaml_text_file(tmp_path):
    path = write(tmp_path, "def main():\n    print('hello')\n\tx = 1\n", "prog.py")
    err = expect_error(path, "", "not valid YAML")
    assert "line" in err.reason


def test_binary_file(tmp_path):
    path = tmp_path / "img.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    expect_error(path, "", "UTF-8")


def test_top_level_list(tmp_path):
    expect_error(write(tmp_path, "- name: x\n- mission: {}\n"), "", "expected a mapping")


def test_top_level_scalar(tmp_path):
    expect_error(write(tmp_path, "just some words\n"), "", "expected a mapping")


def test_duplicate_yaml_keys(tmp_path):
    text = yaml.safe_dump(base(), sort_keys=False).replace(
        "  v_max: 1.8\n", "  v_max: 1.8\n  v_max: 9.0\n"
    )
    expect_error(write(tmp_path, text), "pursuer.v_max", "duplicate key 'v_max'", "first at line")


def test_duplicate_top_level_and_nested_list_keys(tmp_path):
    text = yaml.safe_dump(base(), sort_keys=False)
    expect_error(write(tmp_path, text + "name: again\n"), "name", "duplicate key 'name'")
    nested = text.replace("  margin: 0.4\n", "  margin: 0.4\n  margin: 0.6\n")
    expect_error(write(tmp_path, nested, "n.yaml"), "obstacles[1].margin", "duplicate key")


def test_yaml_nan_and_inf_literals(tmp_path):
    text = yaml.safe_dump(base(), sort_keys=False)
    expect_error(
        write(tmp_path, text.replace("t_int: 5.0", "t_int: .nan")), "mission.t_int", "got nan"
    )
    expect_error(
        write(tmp_path, text.replace("w_v: 1.0", "w_v: .inf"), "i.yaml"), "weights.w_v", "got inf"
    )


def test_python_tags_are_rejected(tmp_path):
    text = yaml.safe_dump(base(), sort_keys=False).replace(
        "description: paper example 2a", "description: !!python/object/apply:os.system ['true']"
    )
    expect_error(write(tmp_path, text), "", "not valid YAML at line")


def test_error_without_file_names_scenario_and_is_a_value_error():
    data = base()
    data["mission"]["t_int"] = "soon"
    with pytest.raises(ValueError) as info:
        scenario_from_dict(data)
    err = info.value
    assert isinstance(err, ScenarioError)
    assert str(err) == "<scenario>: mission.t_int: expected a finite number > 0, got 'soon'"
    assert (err.source, err.key_path) == ("<scenario>", "mission.t_int")
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err)


def test_top_level_not_mapping_from_dict():
    with pytest.raises(ScenarioError, match=r"^<scenario>: expected a mapping"):
        scenario_from_dict([1, 2])


# ------------------------------------------------------- good input
def test_full_scenario_round_trips(tmp_path):
    data = base()
    data["solver"] = {
        "nodes": 60,
        "method": "both",
        "max_starts": 8,
        "safety_epsilon": 1e-3,
        "tolerance": 1e-6,
    }
    data["controller"] = {
        "mode": "shrinking",
        "replan_period": 1,
        "sample_period": 0.5,
        "intent": {"method": "least-squares", "degree": 1, "window": 6},
    }
    data["robot"] = {"kind": "udp", "seed": 7}
    path = write(tmp_path, yaml.safe_dump(data, sort_keys=False))
    s = load_scenario(path)
    assert isinstance(s, Scenario) and s.source == path
    assert s.name == "example-2a-transverse" and s.description == "paper example 2a"
    assert (s.mission.t_int, s.mission.intercept_radius) == (5.0, 0.3)
    assert s.pursuer.start == (3.0, 3.0) and s.pursuer.v_max == 1.8 and s.pursuer.radius == 0.22
    assert s.pursuer.heading == pytest.approx(math.pi / 2)
    assert (s.weights.w_d, s.weights.w_v, s.weights.w_b) == (0.2, 1.0, 0.8)
    assert s.target.radius == 0.1 and s.target.motion == Linear(
        start=(7.0, 6.0), velocity=(0.0, 0.2)
    )
    crosser, post = s.obstacles
    assert (crosser.name, crosser.margin, crosser.radius, crosser.w_b) == ("crosser", 0.5, 0.2, 0.8)
    assert (post.name, post.margin, post.radius, post.w_b) == ("post", 0.4, 0.1, 1.5)
    assert post.motion == Static(start=(0.0, 0.0))
    c = math.sqrt(2)
    assert crosser.motion.velocity == pytest.approx((-c, c))
    assert crosser.motion.acceleration == (0.0, 0.0)
    assert (s.solver.nodes, s.solver.method, s.solver.max_starts) == (60, "both", 8)
    assert (s.solver.safety_epsilon, s.solver.tolerance) == (1e-3, 1e-6)
    assert s.closed_loop and s.controller.replan_period == 1.0 and s.controller.sample_period == 0.5
    assert (s.controller.intent.method, s.controller.intent.degree, s.controller.intent.window) == (
        "least-squares",
        1,
        6,
    )
    assert (s.robot.kind, s.robot.seed) == ("udp", 7)


def test_defaults_and_minimal_closed_loop():
    data = base()
    for key in ("description", "obstacles"):
        del data[key]
    for section, key in (
        ("mission", "intercept_radius"),
        ("pursuer", "heading_deg"),
        ("pursuer", "radius"),
        ("target", "radius"),
    ):
        del data[section][key]
    data["mission"]["t_int"] = 5  # ints are accepted for floats
    data["controller"] = {"mode": "shrinking"}
    s = scenario_from_dict(data)
    assert s.source is None and s.obstacles == () and s.description == ""
    assert isinstance(s.mission.t_int, float) and s.mission.intercept_radius == 0.4
    assert (s.pursuer.heading, s.pursuer.radius, s.target.radius) == (0.0, 0.2, 0.1)
    assert s.closed_loop and s.controller.intent.method == "neville"
    assert s.solver.nodes == 50 and s.robot.kind == "unicycle"
    data["obstacles"] = []
    assert scenario_from_dict(data).obstacles == ()


def test_check_feasible_and_source_of_built_scenario():
    check_feasible(scenario_from_dict(base()))  # passes
    s = scenario_from_dict(base(), source="x.yaml")
    assert str(s.source) == "x.yaml"
    data = base()
    data["pursuer"]["v_max"] = 1.0
    with pytest.raises(ScenarioError, match=r"^x\.yaml: target\.motion: target out of reach"):
        scenario_from_dict(data, source="x.yaml")


def motion_of(law):
    data = base()
    data["target"]["motion"] = law
    data["obstacles"] = []
    data["pursuer"]["v_max"] = 100.0
    return scenario_from_dict(data).target.motion


def test_static_law():
    law = motion_of({"type": "static", "position": [1, 2]})
    assert np.allclose(law.position(3.0), [1, 2])


def test_linear_with_vector_acceleration():
    law = motion_of(
        {"type": "linear", "start": [1, 2], "velocity": [0.5, -1], "acceleration": [0.2, 0.4]}
    )
    # start + v*2 + a*2^2/2
    assert np.allclose(law.position(2.0), [1 + 1.0 + 0.4, 2 - 2.0 + 0.8])
    assert np.allclose(law.position(0.0), [1, 2])


def test_linear_speed_heading_and_scalar_acceleration():
    law = motion_of(
        {"type": "linear", "start": [0, 0], "speed": 2, "heading_deg": 90, "acceleration": 1}
    )
    assert isinstance(law, Linear)
    assert np.allclose(law.velocity, [0, 2], atol=1e-12) and np.allclose(
        law.acceleration, [0, 1], atol=1e-12
    )
    assert np.allclose(law.position(2.0), [0, 4 + 2], atol=1e-12)


def test_scalar_acceleration_along_velocity():
    law = motion_of({"type": "linear", "start": [0, 0], "velocity": [3, 4], "acceleration": -0.5})
    assert np.allclose(law.acceleration, [-0.3, -0.4])
    assert np.allclose(law.position(2.0), [6 - 0.6, 8 - 0.8])


def test_scalar_acceleration_from_rest_uses_heading():
    law = motion_of(
        {"type": "linear", "start": [1, 1], "speed": 0, "heading_deg": 180, "acceleration": 2}
    )
    assert np.allclose(law.position(1.0), [0, 1], atol=1e-12)
    law = motion_of(
        {
            "type": "linear",
            "start": [1, 1],
            "velocity": [0, 0],
            "heading_deg": -90,
            "acceleration": 2,
        }
    )
    assert np.allclose(law.position(1.0), [1, 0], atol=1e-12)


def test_arc_law():
    law = motion_of(
        {"type": "arc", "start": [1, 1], "speed": 1, "heading_deg": 0, "turn_rate_deg": 90}
    )
    assert isinstance(law, Arc) and law.turn_rate == pytest.approx(math.pi / 2)
    r = 2 / math.pi  # quarter circle after 1 s, half after 2 s
    assert np.allclose(law.position(1.0), [1 + r, 1 + r])
    assert np.allclose(law.position(2.0), [1, 1 + 2 * r], atol=1e-12)
    straight = motion_of(
        {"type": "arc", "start": [0, 0], "speed": 2, "heading_deg": 45, "turn_rate_deg": 0}
    )
    assert np.allclose(straight.position(1.0), [math.sqrt(2), math.sqrt(2)])


def test_waypoints_law():
    law = motion_of({"type": "waypoints", "points": [[0, 0, 0], [2, 4, 0], [3, 4, 1]]})
    assert isinstance(law, Waypoints) and law.start == (0.0, 0.0)
    assert np.allclose(law.position(1.0), [2, 0])
    assert np.allclose(law.position(2.5), [4, 0.5])
    assert np.allclose(law.position(10.0), [4, 1])
    single = motion_of({"type": "waypoints", "points": [[0, 5, 5]]})
    assert np.allclose(single.position(3.0), [5, 5])


def test_phases_law_is_continuous():
    law = motion_of(
        {
            "type": "phases",
            "start": [1, 0],
            "segments": [
                {"duration": 2, "motion": {"type": "linear", "velocity": [1, 0]}},
                {"duration": 1, "motion": {"type": "static"}},
                {"duration": 2, "motion": {"type": "waypoints", "points": [[0, 0, 0], [1, 0, 2]]}},
                {
                    "duration": 1,
                    "motion": {"type": "arc", "speed": 1, "heading_deg": 90, "turn_rate_deg": 0},
                },
            ],
        }
    )
    assert isinstance(law, Phases) and len(law.segments) == 4
    assert np.allclose(
        law.position([0, 1, 2, 3, 4, 5, 6, 7]),
        [[1, 0], [2, 0], [3, 0], [3, 0], [3, 2], [3, 2], [3, 3], [3, 4]],
        atol=1e-12,
    )
    eps = 1e-9
    for boundary in (2.0, 3.0, 5.0):
        before, after = law.position(boundary - eps), law.position(boundary + eps)
        assert np.allclose(before, after, atol=1e-6)


# ------------------------------------------------------- robustness
ANY_VALUE = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)


def _slots(d):
    """Every (container, key) pair inside the nested scenario data."""
    for k, v in d.items() if isinstance(d, dict) else enumerate(d):
        yield d, k
        if isinstance(v, (dict, list)):
            yield from _slots(v)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_corruption_is_a_scenario_or_one_line_error(data):
    scenario = base()
    slots = list(_slots(scenario))
    container, key = data.draw(st.sampled_from(slots))
    if data.draw(st.booleans()) and isinstance(container, dict):
        del container[key]
    else:
        container[key] = data.draw(ANY_VALUE)
    try:
        assert isinstance(scenario_from_dict(scenario), Scenario)
    except ScenarioError as err:
        assert "\n" not in str(err) and str(err).startswith("<scenario>: ")


def test_alias_bomb_is_reported_quickly(tmp_path):
    # 10**9 leaves if expanded; the message must render it in bounded size and time.
    chain = ", ".join(
        f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 10 if i else ["x"] * 10) + "]" for i in range(10)
    )
    doc = yaml.safe_dump(base(), sort_keys=False).replace(
        "description: paper example 2a", f"description: [{chain}]"
    )
    err = expect_error(write(tmp_path, doc), "description", "expected a string, got [")
    assert len(str(err)) < 400


def test_odd_keys_stay_on_one_line():
    data = base()
    data["weights"]["w\nv"] = 1
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert "\n" not in str(info.value) and info.value.key_path == "weights.'w\\nv'"
