"""Benchmark planners (APF, DP, RG, ICQO) and ``pursuit-compare``.

Laws on geometries with a known answer, then closed-loop runs of every method
on two scenarios not shipped in scenarios/, whose reported RMSTE and CE are
recomputed here from ``executed`` and the ground-truth motion laws.
"""

import copy
import json
import math

import numpy as np
import pytest

from pursuit_ocp import scenario_from_dict
from pursuit_ocp.planning.baselines import (
    METHODS,
    ArtificialPotentialField,
    DeviatedPursuit,
    ICQOPlanner,
    RendezvousGuidance,
    Situation,
    collision_cones,
    make_planner,
)
from pursuit_ocp.cli.compare import main
from pursuit_ocp.compare import compare, comfort_metrics
from pursuit_ocp.scenario.motion import Linear, Static
from pursuit_ocp.planning.multistart import plan_direct
from pursuit_ocp.model.problem import ProblemData


def problem(
    start=(0.0, 0.0),
    target=(4.0, 3.0),
    obstacles=(),
    margins=(),
    *,
    t0=0.0,
    t_final=5.0,
    v_max=2.0,
    w_d=0.2,
    w_v=1.0,
    w_b=0.5,
):
    """A ProblemData with static target/obstacles unless callables are given."""
    as_law = lambda p: p if callable(p) else Static(start=tuple(p)).position  # noqa: E731
    return ProblemData(
        start=np.asarray(start, float),
        t0=t0,
        t_final=t_final,
        target=as_law(target),
        obstacles=tuple(as_law(o) for o in obstacles),
        margins=np.asarray(margins, float),
        w_b=np.full(len(obstacles), w_b),
        w_d=w_d,
        w_v=w_v,
        v_max=v_max,
        names=tuple(f"o{i}" for i in range(len(obstacles))),
    )


def law_part(result):
    """Indices of the plan's intervals driven by the law (before terminal homing)."""
    return slice(0, result.diagnostics.law_steps)


# ------------------------------------------------------------------ laws, known answers


@pytest.mark.parametrize(
    "planner",
    [ArtificialPotentialField(), DeviatedPursuit(delta=0.0), RendezvousGuidance()],
    ids=["apf", "dp0", "rg"],
)
def test_reactive_laws_head_straight_at_a_static_target(planner):
    data = problem(start=(1.0, -1.0), target=(5.0, 2.0))
    res = planner(data)
    tr = res.trajectory
    assert res.success and res.method == planner.method
    los = math.atan2(3.0, 4.0)
    moving = tr.v[:-1] > 1e-9
    assert np.allclose(tr.theta[:-1][moving], los, atol=1e-9)
    # every point on the segment from the start to the target, and the end on the target
    rel = tr.positions - data.start
    assert np.max(np.abs(rel[:, 0] * 3.0 - rel[:, 1] * 4.0)) < 1e-9
    assert np.allclose(tr.positions[-1], [5.0, 2.0], atol=1e-12)
    assert tr.t[0] == 0.0 and tr.t[-1] == 5.0 and np.all(tr.v < data.v_max)


def test_deviated_pursuit_keeps_the_deviation_angle():
    delta = 0.4
    data = problem(start=(0.0, 0.0), target=(3.0, 0.0), t_final=10.0, v_max=1.0)
    res = DeviatedPursuit(delta=delta)(data)
    tr = res.trajectory
    k = law_part(res)
    assert res.diagnostics.law_steps > 50
    los = np.arctan2(0.0 - tr.y[k], 3.0 - tr.x[k])
    dev = (tr.theta[k] - los + np.pi) % (2 * np.pi) - np.pi
    assert np.allclose(dev, delta, atol=1e-9)
    # speed policy: distance over time-to-go
    dist = np.hypot(3.0 - tr.x[k], -tr.y[k])
    assert np.allclose(tr.v[k], dist / (10.0 - tr.t[k]), rtol=1e-9)
    assert np.allclose(tr.positions[-1], [3.0, 0.0], atol=1e-12)


def test_rendezvous_matches_target_velocity_with_the_gain_law():
    target = Linear(start=(4.0, 0.0), velocity=(0.0, 0.3)).position
    data = problem(start=(0.0, 0.0), target=target, t_final=8.0)
    res = RendezvousGuidance(gain=3.0)(data)
    tr = res.trajectory
    # tracking error decays like (t_go / T)^N: at t = T/2 it is 1/8 of the initial one
    s = tr.sample(np.array([0.0, 4.0]))
    err = [
        math.hypot(
            s["x"][i] - target(np.array([tt]))[0, 0], s["y"][i] - target(np.array([tt]))[0, 1]
        )
        for i, tt in enumerate((0.0, 4.0))
    ]
    assert err[1] == pytest.approx(err[0] / 8.0, rel=0.05)


def test_icqo_without_tracking_or_obstacles_is_the_constant_speed_line():
    """With w_d = 0 and no obstacle term, J_Q = w_u int v^2: the straight line at L/T,
    the same closed form as the log-barrier's (whose -w_v ln(v_max - v) is convex too)."""
    data = problem(start=(0.0, 0.0), target=(3.0, 4.0), t_final=5.0, w_d=0.0)
    res = ICQOPlanner(nodes=20, max_starts=2)(data)
    assert res.success
    speed = 5.0 / 5.0
    assert np.allclose(res.trajectory.v, speed, atol=1e-5)
    assert np.allclose(res.trajectory.theta, math.atan2(4, 3), atol=1e-5)
    assert res.cost == pytest.approx(data.w_v * speed**2 * 5.0, rel=1e-6)
    lb = plan_direct(data, nodes=20, max_starts=2)
    assert np.allclose(lb.trajectory.v, speed, atol=1e-5)
    assert np.allclose(lb.trajectory.positions, res.trajectory.positions, atol=1e-5)


def test_icqo_keeps_the_hard_margin_around_an_obstacle_on_the_line():
    data = problem(
        start=(0.0, 0.0), target=(4.0, 0.0), obstacles=[(2.0, 0.05)], margins=[0.5], t_final=5.0
    )
    res = ICQOPlanner(nodes=30, max_starts=4)(data)
    assert res.success
    gap = np.hypot(res.trajectory.x - 2.0, res.trajectory.y - 0.05)
    assert gap.min() >= 0.5 + 0.05 - 1e-4  # margin + margin_buffer at the nodes


def test_apf_repulsion_pushes_away_from_an_obstacle_on_the_line():
    apf = ArtificialPotentialField()

    def sit(obs):
        return Situation(
            0.0,
            5.0,
            np.zeros(2),
            np.array([4.0, 0.0]),
            np.zeros(2),
            np.array([4.0, 0.0]),
            np.array([obs]),
            np.zeros((1, 2)),
            np.array([0.5]),
            2.0,
        )

    u_free = apf.velocity(
        Situation(
            0.0,
            5.0,
            np.zeros(2),
            np.array([4.0, 0.0]),
            np.zeros(2),
            np.array([4.0, 0.0]),
            np.zeros((0, 2)),
            np.zeros((0, 2)),
            np.zeros(0),
            2.0,
        )
    )
    u_on = apf.velocity(sit((1.0, 0.0)))
    assert u_on[0] < u_free[0] and abs(u_on[1]) < 1e-12  # pushed back along the line
    u_above = apf.velocity(sit((1.0, 0.2)))
    assert u_above[1] < 0  # pushed below, away from it
    # the whole plan passes on the far side and keeps the margin
    data = problem(
        start=(0.0, 0.0),
        target=(4.0, 0.0),
        obstacles=[(2.0, 0.1)],
        margins=[0.5],
        t_final=8.0,
        v_max=1.0,
    )
    tr = apf(data).trajectory
    near = np.abs(tr.x - 2.0) < 0.3
    assert np.all(tr.y[near] < 0)
    assert np.hypot(tr.x - 2.0, tr.y - 0.1).min() >= 0.5


def test_apf_local_minimum_is_reported_not_hung():
    data = problem(
        start=(0.0, 0.0),
        target=(4.0, 0.0),
        obstacles=[(2.0, 0.0)],
        margins=[0.5],
        t_final=10.0,
        v_max=1.0,
    )
    res = ArtificialPotentialField()(data)
    assert res.diagnostics.stuck_time > 2.0 and "STUCK" in res.message


def test_collision_cone_uses_relative_velocity():
    s = Situation(
        0.0,
        5.0,
        np.zeros(2),
        np.array([5.0, 0.0]),
        np.zeros(2),
        np.array([5.0, 0.0]),
        np.array([[1.5, 0.0]]),
        np.array([[0.0, 0.0]]),
        np.array([0.5]),
        2.0,
    )
    assert collision_cones(s, np.array([1.0, 0.0]), 1.0, 0.0)
    assert not collision_cones(s, np.array([0.0, 1.0]), 1.0, 0.0)
    moving = s._replace(obstacle_vel=np.array([[1.0, 0.0]]))  # running away as fast
    assert not collision_cones(moving, np.array([1.0, 0.0]), 1.0, 0.0)


def test_make_planner_rejects_unknown_names_and_parameters():
    sc = scenario_from_dict(SCENARIO_A)
    with pytest.raises(ValueError, match="unknown method"):
        make_planner("pure-magic", sc)
    with pytest.raises(ValueError, match="deviated-pursuit"):
        make_planner("deviated-pursuit", sc, deltaa=0.1)
    assert make_planner("icqo", sc).nodes == sc.solver.nodes


# ------------------------------------------------------------------ closed loop, unseen

SCENARIO_A = {
    "name": "unseen-crossing",
    "mission": {"t_int": 6.0},
    "pursuer": {"start": [0.0, 0.0], "heading_deg": 20, "v_max": 1.5},
    "weights": {"w_d": 0.2, "w_v": 1.0, "w_b": 0.5},
    "target": {"motion": {"type": "linear", "start": [4.0, 1.0], "velocity": [0.0, 0.25]}},
    "obstacles": [
        {
            "name": "crosser",
            "margin": 0.4,
            "motion": {"type": "linear", "start": [2.2, -1.0], "velocity": [0.0, 0.3]},
        }
    ],
    "solver": {"nodes": 24, "max_starts": 4},
    "controller": {"mode": "shrinking"},
    "robot": {"seed": 3},
}

SCENARIO_B = {
    "name": "unseen-two-obstacles",
    "mission": {"t_int": 5.0},
    "pursuer": {"start": [0.0, 0.0], "heading_deg": -10, "v_max": 1.6},
    "weights": {"w_d": 0.3, "w_v": 1.0, "w_b": 0.6},
    "target": {
        "motion": {
            "type": "arc",
            "start": [3.5, -1.0],
            "speed": 0.3,
            "heading_deg": 90,
            "turn_rate_deg": 10,
        }
    },
    "obstacles": [
        {"name": "post", "margin": 0.35, "motion": {"type": "static", "position": [1.7, -0.5]}},
        {
            "name": "walker",
            "margin": 0.3,
            "motion": {"type": "linear", "start": [3.0, 1.5], "velocity": [-0.2, -0.25]},
        },
    ],
    "solver": {"nodes": 20, "max_starts": 4},
    "robot": {"seed": 11},
}


def independent(executed, scenario, sub=10):
    """RMSTE and CE from executed arrays and the true target law, numpy only."""
    t, x, y, v = (np.asarray(executed[k], float) for k in ("t", "x", "y", "v"))
    s = np.linspace(0.0, 1.0, sub, endpoint=False)
    td = np.concatenate([(t[:-1, None] + np.diff(t)[:, None] * s).ravel(), t[-1:]])
    q = scenario.target.motion.position(td)
    e2 = (np.interp(td, t, x) - q[:, 0]) ** 2 + (np.interp(td, t, y) - q[:, 1]) ** 2
    rmste = math.sqrt(np.sum(0.5 * (e2[1:] + e2[:-1]) * np.diff(td)) / (t[-1] - t[0]))
    ce = float(np.sum(0.5 * (v[1:] ** 2 + v[:-1] ** 2) * np.diff(t)))
    return rmste, ce


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``pursuit-compare`` on scenario A (a YAML written here), all methods, JSON and plot."""
    import yaml

    d = tmp_path_factory.mktemp("compare")
    path = d / "a.yaml"
    path.write_text(yaml.safe_dump(SCENARIO_A))
    code = main([str(path), "--json", str(d / "out.json"), "--plot", str(d / "out.png")])
    return code, json.loads((d / "out.json").read_text()), d


def test_cli_every_method_flies_and_reports(cli_run):
    code, out, d = cli_run
    assert code in (0, 1)
    assert list(out["methods"]) == list(METHODS)
    assert (d / "out.png").stat().st_size > 10_000
    sc = scenario_from_dict(SCENARIO_A)
    for name, entry in out["methods"].items():
        ex, m = entry["executed"], entry["metrics"]
        assert entry["outcome"] in ("ok", "margin_violated", "missed"), name
        assert len(ex["t"]) > 100 and ex["t"][0] == 0.0
        for key in (
            "rmste",
            "ce",
            "pv",
            "msm",
            "final_miss",
            "intercepted",
            "peak_angular_rate",
            "rms_acceleration",
            "heading_reversals",
        ):
            assert key in m, (name, key)
        rmste, ce = independent(ex, sc)
        assert m["rmste"] == pytest.approx(rmste, rel=0.02), name
        assert m["ce"] == pytest.approx(ce, rel=0.02), name
        assert any(not r["fallback"] for r in entry["replans"]), name


def test_api_on_a_second_scenario_recomputes(tmp_path):
    sc = scenario_from_dict(SCENARIO_B)  # open loop: flown closed loop by compare()
    result = compare(sc)
    assert result.scenario.closed_loop and result.scenario.robot.max_speed >= 1.6
    for name, run in result.runs.items():
        ex = run.mission.executed
        arrays = {k: getattr(ex, k) for k in ("t", "x", "y", "v")}
        rmste, ce = independent(arrays, sc)
        assert run.mission.metrics.rmste == pytest.approx(rmste, rel=0.02), name
        assert run.mission.metrics.ce == pytest.approx(ce, rel=0.02), name
        assert run.mission.plan is not None and run.mission.plan.method in (
            "direct",
            "apf",
            "deviated-pursuit",
            "rendezvous",
            "icqo",
        )
        c = comfort_metrics(ex)
        assert c.peak_angular_rate <= sc.robot.max_turn_rate + 1e-9 and c.rms_acceleration >= 0
    assert "log-barrier" in result.table() and "icqo" in result.table()
    # the same camera frames (seeded noise) for every method: the same predictions
    ref = result.runs["log-barrier"].mission.measurements
    for run in result.runs.values():
        for key, (times, pos) in run.mission.measurements.items():
            n = min(len(times), len(ref[key][0]))
            assert n > 5 and np.array_equal(pos[:n], ref[key][1][:n])


def test_own_planner_plugs_into_the_same_loop():
    """A user's planner (here: pure pursuit via the public base class) runs alongside."""

    class Straight(DeviatedPursuit):
        method = "mine"

    sc = scenario_from_dict(copy.deepcopy(SCENARIO_A))
    result = compare(sc, ["mine"], planners={"mine": Straight(delta=0.0)})
    assert result.runs["mine"].mission.plan.method == "mine"


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--methods", "apf,warp-drive"], "unknown method 'warp-drive'"),
        (["--methods", ","], "empty list"),
    ],
)
def test_cli_bad_methods_exit_2(tmp_path, capsys, argv, needle):
    import yaml

    path = tmp_path / "a.yaml"
    path.write_text(yaml.safe_dump(SCENARIO_A))
    assert main([str(path), *argv]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_cli_missing_file_exits_2(capsys):
    assert main(["/nonexistent/scenario.yaml"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
