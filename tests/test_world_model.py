"""Tests of the world model (issue 17): obstacle shapes and their minimum enclosing circles,
the true-shape clearance, the radii warning and ``--strict``."""

import copy
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings, strategies as st

from pursuit_ocp.cli.solve import main
from pursuit_ocp.errors import ScenarioError
from pursuit_ocp.evaluation.metrics import compute_metrics
from pursuit_ocp.planning.plan import plan
from pursuit_ocp.scenario.loader import load_scenario, scenario_from_dict
from pursuit_ocp.scenario.motion import Waypoints
from pursuit_ocp.scenario.radii import scenario_warnings
from pursuit_ocp.scenario.shapes import min_enclosing_circle, motion_heading

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = ROOT / "scenarios" / "corridor-box.yaml"

BASE = {
    "name": "world-base",
    "mission": {"t_int": 5.0},
    "pursuer": {"start": [0.0, 0.0], "v_max": 1.8, "radius": 0.2},
    "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.2},
    "target": {"motion": {"type": "static", "position": [5.0, 0.0]}},
    "obstacles": [
        {"name": "thing", "margin": 1.0, "motion": {"type": "static", "position": [2.5, 2.0]}}
    ],
}


def _scenario(**obstacle):
    data = copy.deepcopy(BASE)
    data["obstacles"][0].update(obstacle)
    for key in [k for k, v in obstacle.items() if v is None]:
        del data["obstacles"][0][key]
    return scenario_from_dict(data)


# ---------------------------------------------------------------- the enclosing circle


def _brute_force_radius(points):
    """The smallest of the circles through 2 or 3 of the points that contain them all."""
    pts = np.asarray(points, dtype=float)
    best = math.inf

    def covers(c, r):
        return np.all(np.hypot(*(pts - c).T) <= r + 1e-9)

    for a, b in itertools.combinations(pts, 2):
        c, r = (a + b) / 2, math.hypot(*(a - b)) / 2
        if r < best and covers(c, r):
            best = r
    for a, b, c in itertools.combinations(pts, 3):
        m = np.array([[b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]])
        if abs(np.linalg.det(m)) < 1e-9:
            continue
        rhs = 0.5 * np.array([b @ b - a @ a, c @ c - a @ a])
        centre = np.linalg.solve(m, rhs)
        r = math.hypot(*(a - centre))
        if r < best and covers(centre, r):
            best = r
    return best


coordinate = st.floats(-10, 10, allow_nan=False).map(lambda v: round(v, 3))


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=10, unique=True))
def test_minimum_enclosing_circle_contains_every_vertex_and_is_the_smallest(points):
    centre, radius = min_enclosing_circle(points)
    pts = np.asarray(points, dtype=float)
    assert np.all(np.hypot(*(pts - centre).T) <= radius + 1e-9)
    assert radius == pytest.approx(_brute_force_radius(points), abs=1e-9)


def test_circles_of_the_three_kinds():
    box = _scenario(shape={"box": [1.2, 0.5]}).obstacles[0]
    assert box.radius == pytest.approx(math.hypot(0.6, 0.25), abs=1e-12)
    ellipse = _scenario(shape={"ellipse": [0.7, 0.3]}).obstacles[0]
    assert ellipse.radius == 0.7 and ellipse.shape.centre == (0.0, 0.0)
    # an L-shaped (concave) polygon: its hull is circled; the centre is off the origin
    poly = _scenario(
        shape={"polygon": [[0, 0], [2, 0], [2, 0.5], [0.5, 0.5], [0.5, 2], [0, 2]]}
    ).obstacles[0]
    assert poly.radius == pytest.approx(math.hypot(1, 1), abs=1e-12)
    assert poly.shape.centre == pytest.approx((1.0, 1.0), abs=1e-12)
    # the plan works with the circle's centre: the reference point plus the offset
    assert poly.motion.position(0.0) == pytest.approx([3.5, 3.0], abs=1e-12)


def test_clearance_sets_the_margin_and_an_offset_centre_turns_with_the_heading():
    obs = _scenario(
        margin=None,
        clearance=0.1,
        shape={"polygon": [[0, -0.2], [1, -0.2], [1, 0.2], [0, 0.2]], "orientation": "heading"},
        motion={"type": "linear", "start": [2.5, 2.0], "speed": 0.5, "heading_deg": 90},
    ).obstacles[0]
    assert obs.margin == pytest.approx(obs.radius + 0.2 + 0.1, abs=1e-12)
    # heading north: the body's +x offset (0.5, 0) points north
    assert obs.motion.position(1.0) == pytest.approx([2.5, 3.0], abs=1e-6)


def test_a_standing_shape_keeps_its_last_heading():
    law = Waypoints(points=((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), (2.0, 1.0, 0.0), (3.0, 1.0, 1.0)))
    h = motion_heading(law, np.array([0.5, 1.5, 1.99, 2.5]))
    assert h == pytest.approx([0.0, 0.0, 0.0, math.pi / 2], abs=1e-6)


@pytest.mark.parametrize(
    "obstacle, key",
    [
        ({"shape": {"polygon": [[0, 0], [1, 0]]}}, "obstacles[0].shape.polygon"),
        ({"shape": {"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}}, "obstacles[0].shape.polygon"),
        (
            {"shape": {"polygon": [[0, 0], [1, float("nan")], [1, 1]]}},
            "obstacles[0].shape.polygon[1]",
        ),
        ({"shape": {"box": [1.0, float("inf")]}}, "obstacles[0].shape.box"),
        ({"shape": {"box": [1, 1], "ellipse": [1, 1]}}, "obstacles[0].shape"),
        ({"shape": {"box": [1, 1]}, "radius": 0.3}, "obstacles[0].radius"),
        ({"shape": {"box": [1, 1]}, "clearance": 0.1}, "obstacles[0].clearance"),
        ({"clearance": 0.1, "margin": None}, "obstacles[0].clearance"),
        ({"shape": {"box": [1, 1], "orientation": "north"}}, "obstacles[0].shape.orientation"),
    ],
)
def test_bad_shapes_are_one_error_naming_the_key(obstacle, key):
    with pytest.raises(ScenarioError) as err:
        _scenario(**obstacle)
    assert err.value.key_path == key and "\n" not in str(err.value)


# ---------------------------------------------------------------- the true-shape clearance


def _box_clearance(scenario, traj, dt=2e-4):
    """Independent: pose the box analytically (an arc law, heading = heading + turn rate t),
    move the pursuer into its frame and take the point-to-box distance."""
    spec = yaml.safe_load(CORRIDOR.read_text())["obstacles"][0]
    length, width = spec["shape"]["box"]
    m = spec["motion"]
    h0, w, v = math.radians(m["heading_deg"]), math.radians(m["turn_rate_deg"]), m["speed"]
    t = np.arange(traj.t[0], traj.t[-1], dt)
    px, py = np.interp(t, traj.t, traj.x), np.interp(t, traj.t, traj.y)
    heading = h0 + w * t
    cx = m["start"][0] + v / w * (np.sin(heading) - math.sin(h0))
    cy = m["start"][1] + v / w * (math.cos(h0) - np.cos(heading))
    c, s = np.cos(heading), np.sin(heading)
    bx, by = c * (px - cx) + s * (py - cy), -s * (px - cx) + c * (py - cy)
    gap = np.hypot(np.maximum(np.abs(bx) - length / 2, 0), np.maximum(np.abs(by) - width / 2, 0))
    return float(np.min(gap)) - scenario.pursuer.radius


def test_the_corridor_box_is_passed_with_the_clearance_asked_for():
    scenario = load_scenario(CORRIDOR)
    result = plan(scenario)
    assert result.success
    metrics = compute_metrics(result.trajectory, scenario)
    measured = metrics.shape_clearance["cart"]
    assert measured == pytest.approx(_box_clearance(scenario, result.trajectory), abs=2e-4)
    assert measured >= scenario.obstacles[0].clearance - 1e-3
    assert metrics.to_dict()["shape_clearance"] == {"cart": measured}


def test_metrics_of_unshaped_scenarios_have_no_shape_clearance():
    scenario = _scenario()
    result = plan(scenario)
    assert "shape_clearance" not in compute_metrics(result.trajectory, scenario).to_dict()


# ---------------------------------------------------------------- the radii warning


def _write(tmp_path, **obstacle):
    data = copy.deepcopy(BASE)
    data["obstacles"][0].update(obstacle)
    path = tmp_path / "thin.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_margin_below_the_radii_is_a_warning_in_summary_and_json(tmp_path, capsys):
    path = _write(tmp_path, margin=0.25, radius=0.1)
    (warning,) = scenario_warnings(load_scenario(path))
    assert warning.kind == "radii" and warning.key == "obstacles[0].margin"
    assert "holds" in warning.message  # 0.25^2 > 0.1^2 + 0.2^2
    assert main([str(path), "--json", str(tmp_path / "out.json")]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "warning" in ln]
    assert len(lines) == 1 and "obstacles[0].margin" in lines[0]
    out = json.loads((tmp_path / "out.json").read_text())
    assert out["warnings"] == [warning.to_dict()]


def test_strict_makes_the_warning_bad_input(tmp_path, capsys):
    path = _write(tmp_path, margin=0.25, radius=0.1)
    assert main([str(path), "--strict"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "obstacles[0].margin" in err
    assert main([str(_write(tmp_path, margin=0.3, radius=0.1)), "--strict"]) == 0
    assert "warning" not in capsys.readouterr().out


def test_no_warning_is_an_empty_list(tmp_path):
    assert main([str(_write(tmp_path)), "--json", str(tmp_path / "o.json")]) == 0
    assert json.loads((tmp_path / "o.json").read_text())["warnings"] == []
