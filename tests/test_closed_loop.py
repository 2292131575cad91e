"""The shrinking-horizon closed loop: robot, rules, fallbacks, random missions, Ex. 3c, CLI."""

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp import scenario_from_dict
from pursuit_ocp.scenario.config import PIDGains, RobotConfig
from pursuit_ocp.mission import (
    LOG_KINDS,
    PIDTracker,
    Settings,
    SimulatedCamera,
    SimulatedUnicycle,
    adapt_settings,
    classify_encounter,
    run_mission,
    scheduled_settings,
)
from pursuit_ocp.planning.plan import default_planner
from pursuit_ocp import ScenarioError, load_scenario
from pursuit_ocp.scenario.motion import Linear, Static
from pursuit_ocp.model.solution import PlanResult, SolverStats, Trajectory

from pursuit_ocp.testing import random_mission

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
CONTRACT_REPLAN_KEYS = {"t", "solve_time_s", "status", "iterations", "fallback"}

SMALL = {
    "name": "small-closed-loop",
    "mission": {"t_int": 5.0},
    "pursuer": {"start": [0.0, 0.0], "heading_deg": 30, "v_max": 1.5},
    "weights": {"w_d": 0.3, "w_v": 1.0, "w_b": 0.8},
    "target": {"motion": {"type": "linear", "start": [4.0, 2.0], "velocity": [0.0, 0.2]}},
    "obstacles": [
        {
            "name": "crosser",
            "margin": 0.4,
            "motion": {"type": "linear", "start": [3.0, -0.5], "velocity": [-0.3, 0.3]},
        }
    ],
    "solver": {"nodes": 30, "max_starts": 4},
    "controller": {"mode": "shrinking"},
}


def small(**sections):
    data = copy.deepcopy(SMALL)
    for key, value in sections.items():
        data[key] = value
    return scenario_from_dict(data)


# ------------------------------------------------------------------ independent check


def independent_outcome(mission, scenario, sub=20):
    """Outcome recomputed from the executed arrays and the motion laws, with numpy only."""
    ex = mission.executed
    t, x, y = ex.t, ex.x, ex.y
    s = np.linspace(0.0, 1.0, sub, endpoint=False)
    td = np.concatenate([(t[:-1, None] + np.diff(t)[:, None] * s).ravel(), t[-1:]])
    xd, yd = np.interp(td, t, x), np.interp(td, t, y)
    msm = {}
    for obs in scenario.obstacles:
        q = obs.motion.position(td)
        msm[obs.name] = float(np.min(np.hypot(xd - q[:, 0], yd - q[:, 1])))
    p_tar = scenario.target.motion.position(np.array([t[-1]]))[0]
    final_miss = float(math.hypot(x[-1] - p_tar[0], y[-1] - p_tar[1]))
    violated = [o.name for o in scenario.obstacles if msm[o.name] < o.margin]
    if not mission.plans:  # no plan was ever adopted (an unconverged feasible one counts)
        outcome = "solver_failed"
    elif violated:
        outcome = "margin_violated"
    elif final_miss > scenario.mission.intercept_radius:
        outcome = "missed"
    else:
        outcome = "ok"
    return outcome, msm, final_miss


def assert_commands_sane(mission, robot_cfg=RobotConfig()):
    c = mission.commands
    assert c.shape[1] == 3 and len(c) > 10
    assert np.all(np.isfinite(c))
    assert np.all(c[:, 1] >= 0.0) and np.all(c[:, 1] <= robot_cfg.max_speed + 1e-12)
    assert np.all(np.abs(c[:, 2]) <= robot_cfg.max_turn_rate + 1e-12)
    ex = mission.executed
    assert all(np.all(np.isfinite(a)) for a in (ex.t, ex.x, ex.y, ex.v, ex.theta))


# ------------------------------------------------------------------ robot and rules


def test_robot_saturates_and_is_reproducible():
    cfg = RobotConfig(seed=3)

    def make():
        return SimulatedUnicycle(
            (0, 0),
            0.0,
            cfg,
            Linear(velocity=(0.2, 0.0)),
            [("o", Static(start=(1.0, 1.0)))],
            sample_period=0.4,
        )

    a, b = make(), make()
    assert a.command(5.0, -100.0) == (cfg.max_speed, -cfg.max_turn_rate)
    assert a.command(float("nan"), float("inf")) == (0.0, 0.0)
    assert a.command(-1.0, 0.1) == (0.0, 0.1)
    first, _ = a.measurements(), b.measurements()
    assert [(m.t, m.kind, m.name) for m in first] == [(0.0, "target", ""), (0.0, "obstacle", "o")]
    for r in (a, b):
        r.command(1.0, 0.5)
        for _ in range(50):
            r.advance(0.02)
    np.testing.assert_array_equal(a.true_state(), b.true_state())
    np.testing.assert_array_equal(a.pose(), b.pose())
    ma, mb = a.measurements(), b.measurements()
    assert [m.t for m in ma] == [0.4, 0.4, 0.8, 0.8]  # captured, delivered 0.1 s later
    for m, n in zip(ma, mb):
        np.testing.assert_array_equal(m.position, n.position)
    # acceleration limit: 1 s at <= 3 m/s^2 from rest reaches the command 1 m/s
    assert a.true_state()[3] == pytest.approx(1.0)
    # capture-time stamps: the target measured at 0.4 s is near its true position then
    assert np.hypot(*(ma[0].position - [0.08, 0.0])) < 5 * cfg.camera_std


def test_camera_delivers_the_first_frame_at_zero_then_after_the_latency():
    law = Linear(start=(1.0, 2.0), velocity=(0.5, 0.0))
    camera = SimulatedCamera(
        [("target", "", law)], period=0.4, std=0.0, latency=0.1, rng=np.random.default_rng(0)
    )
    assert camera.last_target is None
    assert [m.t for m in camera.take(0.0)] == [0.0]
    np.testing.assert_array_equal(camera.last_target, [1.0, 2.0])
    assert camera.take(0.45) == []  # captured at 0.4, not delivered
    (m,) = camera.take(0.5)
    assert (m.t, m.kind, m.name) == (0.4, "target", "")
    np.testing.assert_allclose(m.position, [1.2, 2.0])
    np.testing.assert_array_equal(camera.last_target, m.position)


def test_lead_in_frames_carry_the_initial_velocity_and_leave_later_draws_alone():
    # an arc: before t = 0 the camera sees it at its initial velocity p(0) + v(0) t
    from pursuit_ocp.scenario.motion import Arc

    law = Arc(start=(1.0, 2.0), speed=0.8, heading=0.6, turn_rate=0.5)
    objects = [("target", "", law), ("obstacle", "o", Static(start=(3.0, 0.0)))]
    plain, early = (
        SimulatedCamera(
            objects, period=0.4, std=0.02, latency=0.1, rng=np.random.default_rng(5), lead_in=k
        )
        for k in (0, 3)
    )
    first = early.take(0.0)
    assert [m.t for m in first if m.kind == "target"] == pytest.approx([-1.2, -0.8, -0.4, 0.0])
    v0 = 0.8 * np.array([math.cos(0.6), math.sin(0.6)])
    for m in first[:-2]:
        truth = (np.array([1.0, 2.0]) + v0 * m.t) if m.kind == "target" else np.array([3.0, 0.0])
        assert np.hypot(*(m.position - truth)) < 5 * 0.02
    with pytest.raises(ValueError, match="lead_in must be a non-negative integer"):
        SimulatedCamera(
            objects, period=0.4, std=0.0, latency=0.1, rng=np.random.default_rng(0), lead_in=-1
        )
    with pytest.raises(ScenarioError, match=r"controller\.lead_in_frames"):
        small(controller={"mode": "shrinking", "lead_in_frames": 1.5})
    # the frames from t = 0 on are the same draws as without the lead-in
    for t in (0.0, 0.5, 0.9, 1.3):
        a = plain.take(t)
        b = early.take(t) if t > 0 else first[-2:]
        assert [m.t for m in a] == [m.t for m in b]
        for m, n in zip(a, b):
            np.testing.assert_array_equal(m.position, n.position)


def test_with_lead_in_frames_the_first_plan_knows_the_velocities():
    blind = small(controller={"mode": "shrinking", "lead_in_frames": 0})
    seen, unseen = run_mission(small()), run_mission(blind)
    assert small().controller.lead_in_frames == 3  # the default
    # the target moves at (0, 0.2) m/s from (4, 2): at T_int = 5 s it is at (4, 3)
    truth = np.array([4.0, 3.0])
    assert np.hypot(*(np.array(seen.replans[0]["target_end"]) - truth)) < 0.1
    assert np.hypot(*(np.array(unseen.replans[0]["target_end"]) - truth)) > 0.9
    times, _ = seen.measurements[("target", "")]
    assert times[:4] == pytest.approx([-1.2, -0.8, -0.4, 0.0])
    # both replan early on the first new frame (captured at 0.4 s, delivered 0.1 s later)
    for r in (seen, unseen):
        assert [e.t for e in r.log if e.kind == "early-replan"] == pytest.approx([0.5])
    assert seen.outcome == "ok"


def test_pid_tracks_a_straight_reference():
    cfg = RobotConfig(seed=1)
    robot = SimulatedUnicycle((0.0, 0.3), 0.5, cfg, Static())
    tracker = PIDTracker(PIDGains(), cfg.max_speed, cfg.max_turn_rate)
    t = np.linspace(0, 6, 7)
    ref = Trajectory(
        t=t, x=0.5 * t, y=0 * t, v=np.full(7, 0.5), theta=0 * t, piecewise_constant_controls=True
    )
    for _ in range(300):
        s = ref.sample(robot.time)
        robot.command(*tracker(robot.pose(), s, cfg.sim_step))
        robot.advance(cfg.sim_step)
    s = ref.sample(robot.time)
    assert np.hypot(robot.true_state()[0] - s["x"], robot.true_state()[1] - s["y"]) < 0.05


def _encounter(v_obs, v_p=(1.0, 0.0), offset=(2.0, 0.05)):
    t = np.linspace(0, 3, 61)
    route = np.outer(t, v_p)
    obs = lambda tq: np.asarray(offset) + np.outer(tq, v_obs)  # noqa: E731
    return classify_encounter("o", t, route, np.tile(v_p, (61, 1)), obs, 0.3)


@pytest.mark.parametrize(
    "v_obs, offset, kind, fast",
    [
        ((0.0, 0.0), (2.0, 0.05), "static", False),
        ((-0.8, 0.0), (2.0, 0.05), "head-on", False),
        ((0.3, 0.0), (2.0, 0.05), "overtaking", False),
        ((0.3, -0.6), (1.75, 1.5), "crossing", False),
        ((0.0, -1.5), (2.5, 3.75), "crossing", True),
    ],
)
def test_encounters_are_classified(v_obs, offset, kind, fast):
    enc = _encounter(v_obs, offset=offset)
    assert (enc.kind, enc.fast) == (kind, fast)


def test_following_clear_and_the_rules():
    assert _encounter((1.5, 0.0), offset=(-1.0, 0.05)).kind == "following"
    assert _encounter((0.0, 0.0), offset=(2.0, 3.0)).kind == "clear"
    base = Settings(v_max=1.2, w_b=np.array([1.0, 1.0]))
    slow, why = adapt_settings(base, [_encounter((-0.8, 0.0)), _encounter((0.3, 0.0))], 1.8)
    assert slow.v_max == pytest.approx(0.9) and slow.w_b.tolist() == [1.5, 2.0]
    assert any("head-on" in line for line in why) and any("overtaking" in line for line in why)
    fast, _ = adapt_settings(base, [_encounter((0.3, 0.0)), _encounter((0, 0), offset=(9, 9))], 1.8)
    assert fast.v_max == 1.8 and fast.w_b.tolist() == [2.0, 1.0]


def test_schedule_applies_key_by_key():
    sc = small(
        controller={
            "mode": "shrinking",
            "schedule": [{"t": 1.0, "v_max": 0.8}, {"t": 2.0, "w_b": {"crosser": 2.5}}],
        }
    )
    assert scheduled_settings(sc, 0.5).v_max == 1.5
    s = scheduled_settings(sc, 2.5)
    assert s.v_max == 0.8 and s.w_b.tolist() == [2.5]


@pytest.mark.parametrize(
    "controller, robot, path",
    [
        (
            {"mode": "shrinking", "schedule": [{"t": 1, "w_b": {"crossr": 1}}]},
            None,
            "controller.schedule[0].w_b.crossr",
        ),
        (
            {"mode": "shrinking", "schedule": [{"t": 2, "v_max": 1}, {"t": 1, "v_max": 2}]},
            None,
            "controller.schedule[1].t",
        ),
        (
            {"mode": "shrinking", "schedule": [{"t": 6, "v_max": 1}]},
            None,
            "controller.schedule[0].t",
        ),
        ({"mode": "shrinking", "schedule": [{"v_max": 1}]}, None, "controller.schedule[0].t"),
        ({"mode": "shrinking", "adaptive_rules": "yes"}, None, "controller.adaptive_rules"),
        ({"mode": "shrinking"}, {"sim_step": 0.5}, "robot.sim_step"),
        ({"mode": "shrinking"}, {"pid": {"kp": 1}}, "robot.pid.kp"),
        ({"mode": "shrinking"}, {"camera_std": -0.1}, "robot.camera_std"),
        (
            {"mode": "shrinking", "intent": {"method": "kalman", "measurement_noise": 0}},
            None,
            "controller.intent.measurement_noise",
        ),
    ],
)
def test_closed_loop_keys_are_validated(controller, robot, path):
    sections = {"controller": controller}
    if robot is not None:
        sections["robot"] = robot
    with pytest.raises(ScenarioError) as err:
        small(**sections)
    assert err.value.key_path == path


def test_closed_loop_keys_are_read():
    sc = small(
        controller={
            "mode": "shrinking",
            "adaptive_rules": True,
            "min_horizon": 0.3,
            "intent": {"method": "kalman", "process_noise": 0.2},
        },
        robot={
            "max_turn_rate_deg": 180,
            "odometry_turn_std_deg": 1.0,
            "pid": {"kp_v": 2.0},
            "seed": 9,
        },
    )
    assert sc.controller.adaptive_rules and sc.controller.min_horizon == 0.3
    assert sc.controller.intent.process_noise == 0.2
    assert sc.robot.max_turn_rate == pytest.approx(math.pi)
    assert sc.robot.odometry_turn_std == pytest.approx(math.radians(1.0))
    assert sc.robot.pid.kp_v == 2.0 and sc.robot.pid.kp_w == PIDGains().kp_w
    # only `controller: {mode: shrinking}`: every default is usable
    assert small().robot == RobotConfig()


# ------------------------------------------------------------------ missions


def failing_between(lo, hi, mode):
    """A planner that fails (in one of several ways) for replans with lo <= t0 < hi."""
    calls = []

    def planner(data, initial_guesses=None):
        calls.append(data.t0)
        if lo <= data.t0 < hi:
            if mode == "raise":
                raise RuntimeError("injected failure")
            n = 31
            t = np.linspace(data.t0, data.t_final, n)
            if mode == "nan":
                x = y = np.full(n, np.nan)
            else:  # start -> predicted obstacle (mid-time) -> end
                tm = 0.5 * (data.t0 + data.t_final)
                via = data.obstacle_positions(np.array([tm]))[0, 0]
                pts = np.array([data.start, via, data.target_end()])
                x, y = (np.interp(t, [data.t0, tm, data.t_final], pts[:, j]) for j in (0, 1))
            traj = Trajectory(
                t=t,
                x=x,
                y=y,
                v=np.full(n, 0.5),
                theta=np.zeros(n),
                piecewise_constant_controls=True,
            )
            return PlanResult(
                mode == "through",
                "Injected",
                "injected",
                "direct",
                traj,
                0.0,
                SolverStats("test", "Injected", 3, 0.0, 0.0),
            )
        return inner(data, initial_guesses=initial_guesses)

    inner = default_planner(small())
    planner.calls = calls
    return planner


@pytest.mark.parametrize("mode", ["raise", "nan", "through"])
def test_failed_replans_keep_the_previous_plan(mode):
    sc = small()
    planner = failing_between(1.5, 3.3, mode)
    mission = run_mission(sc, planner=planner)
    failed = [r for r in mission.replans if 1.5 <= r["t"] < 3.3]
    assert len(failed) >= 2 and all(r["fallback"] for r in failed)
    assert all(not r["fallback"] for r in mission.replans if not 1.5 <= r["t"] < 3.3)
    assert all(CONTRACT_REPLAN_KEYS <= set(r) for r in mission.replans)
    assert sum("keeping the previous plan" in e.text for e in mission.log) == len(failed)
    # each failure tried the warm start and one multi-start search
    assert len(planner.calls) == len(mission.replans) + len(failed)
    # the mission continued: later replans adopted, the robot reached the end
    assert mission.replans[-1]["t"] > 3.3 and not mission.replans[-1]["fallback"]
    assert mission.executed.t[-1] >= sc.mission.t_int - sc.controller.intercept_window - 1e-9
    assert_commands_sane(mission)
    assert mission.outcome == independent_outcome(mission, sc)[0] == "ok"
    json.dumps(list(mission.replans), allow_nan=False)


def test_on_plan_hears_every_plan_in_force_and_only_those():
    """The hook the UDP bridge uses: the hold stand-in, then each adopted plan, never a
    failed replan (here: the first plan and replans in [1.5, 3.3) s fail)."""
    sc = small()
    heard = []
    planner = failing_between(0.0, 0.1, "raise")
    failing = failing_between(1.5, 3.3, "nan")
    mission = run_mission(
        sc,
        planner=lambda d, initial_guesses=None: (planner if d.t0 < 0.1 else failing)(
            d, initial_guesses=initial_guesses
        ),
        on_plan=lambda ref, cap: heard.append((ref, cap)),
    )
    adopted = [r for r in mission.replans if not r["fallback"]]
    assert sum(r["fallback"] for r in mission.replans if r["t"] >= 1.5) >= 2  # some not heard
    assert len(heard) == 1 + len(adopted)
    assert heard[0][1] == 0.0 and np.all(heard[0][0].v == 0.0)  # holding position
    for (ref, cap), entry in zip(heard[1:], adopted):
        assert ref.t[0] == pytest.approx(entry["t"]) and cap == pytest.approx(entry["v_max"])


def test_first_plan_failure_holds_then_recovers():
    sc = small()
    mission = run_mission(sc, planner=failing_between(0.0, 0.1, "raise"))
    assert mission.replans[0]["fallback"] and "holding position" in mission.log[1].text
    assert mission.plan is mission.plans[0] and mission.plan.trajectory.t[0] > 0
    assert np.all(mission.commands[mission.commands[:, 0] < mission.plan.trajectory.t[0], 1] == 0)
    assert_commands_sane(mission)
    assert mission.outcome == independent_outcome(mission, sc)[0]


def _random_rate(seeds):
    results = []
    for seed in seeds:
        sc = random_mission(np.random.default_rng(5000 + seed))
        mission = run_mission(sc)
        outcome, msm, miss = independent_outcome(mission, sc)
        assert mission.outcome == outcome, (seed, mission.log)
        assert mission.metrics.final_miss == pytest.approx(miss, abs=1e-9)
        for name, d in msm.items():  # dense polyline vs refined minimum
            assert mission.metrics.msm[name] == pytest.approx(d, abs=2e-3)
            assert mission.metrics.msm[name] <= d + 1e-9
        assert_commands_sane(mission)
        results.append(outcome == "ok")
    return float(np.mean(results))


def test_random_missions_intercept_safely():
    assert _random_rate(range(200, 210)) >= 0.9


@pytest.mark.slow
def test_random_missions_intercept_safely_large():
    assert _random_rate(range(300, 400)) >= 0.9


def test_ex3c_intercepts_with_one_replan_per_update_period():
    sc = load_scenario(SCENARIOS / "ex3c-multiphase.yaml")
    mission = run_mission(sc)
    assert mission.outcome == "ok" == independent_outcome(mission, sc)[0]
    expected = sc.mission.t_int / sc.controller.replan_period  # 24.2
    # one replan per period at least, and one more for each retry of a replan that ran out
    # of its deadline (at the next target frame, logged 'retry'; the schedule follows it)
    times = np.array([r["t"] for r in mission.replans])
    assert np.all(np.diff(times) <= sc.controller.replan_period + 1e-9)
    retries = sum(e.kind == "retry" for e in mission.log)
    assert retries <= sum(r["deadline"] for r in mission.replans)  # each follows one
    assert expected - 1 <= len(mission.replans) <= expected + 2 + retries
    # every replan is adopted, unless it ran out of controller.replan_budget (10 ms)
    assert all(r["deadline"] for r in mission.replans if r["fallback"])

    def first_after(t):  # replans follow the frames: the first one at or after t applies it
        return next(r for r in mission.replans if r["t"] >= t - 1e-9)

    def scheduled(t, v):  # the schedule's v_max, raised by speed_relief after k fallbacks in a row
        k, replans = 0, mission.replans
        i = replans.index(first_after(t))
        while i - 1 - k >= 0 and replans[i - 1 - k]["fallback"]:
            k += 1
        return v + (0.999 * sc.robot.max_speed - v) * (1 - 2.0**-k) if v < 1.8 else v

    assert first_after(2.4)["v_max"] == pytest.approx(scheduled(2.4, 1.0), abs=1e-4)
    assert first_after(9.6)["v_max"] == 1.8
    assert first_after(9.6)["w_b"] == {"static-then-arc": 2.0, "accelerating": 0.2}
    assert first_after(6.4)["v_max"] == pytest.approx(scheduled(6.4, 0.5), abs=1e-4)
    assert_commands_sane(mission)


def test_cli_closed_loop_json_plot_and_animation(tmp_path):
    import yaml

    from pursuit_ocp.cli.solve import main
    from pursuit_ocp.evaluation.metrics import compute_metrics

    data = copy.deepcopy(SMALL)
    data["mission"]["t_int"] = 4.0
    data["solver"]["nodes"] = 20
    data["controller"] = {"mode": "shrinking", "adaptive_rules": True}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    out, png, gif = tmp_path / "r.json", tmp_path / "r.png", tmp_path / "r.gif"
    code = main([str(path), "--json", str(out), "--plot", str(png), "--animate", str(gif)])
    res = json.loads(out.read_text())
    assert code == {"ok": 0, "margin_violated": 1, "missed": 1}[res["outcome"]]
    assert res["mode"] == "shrinking" and res["plan"]["t"][0] == 0.0
    ex = res["executed"]
    assert len({len(ex[k]) for k in ("t", "x", "y", "v", "theta")}) == 1 and len(ex["t"]) > 100
    assert all(CONTRACT_REPLAN_KEYS <= set(r) for r in res["replans"])
    sc = load_scenario(path)
    traj = Trajectory(**{k: np.array(ex[k]) for k in ("t", "x", "y", "v", "theta")})
    m = compute_metrics(traj, sc).to_dict()
    assert m["final_miss"] == pytest.approx(res["metrics"]["final_miss"])
    assert m["msm"] == pytest.approx(res["metrics"]["msm"])
    assert png.stat().st_size > 10_000 and gif.read_bytes()[:3] == b"GIF"
    log = res["log"]  # structured: {t, kind, text, ...}; the last entry is the outcome
    assert all({"t", "kind", "text"} <= set(e) for e in log)
    assert {e["kind"] for e in log} <= set(LOG_KINDS)
    assert log[-1]["kind"] == "outcome" and log[-1]["outcome"] == res["outcome"]
    assert log[-1]["final_miss"] == pytest.approx(res["metrics"]["final_miss"])
    assert [e["t"] for e in log] == sorted(e["t"] for e in log)
    adopted = [e["t"] for e in log if e["kind"] == "replan"]
    assert adopted == [r["t"] for r in res["replans"] if not r["fallback"]]
