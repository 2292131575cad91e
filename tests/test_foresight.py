"""The estimator: the predictor chosen on each object's own innovations, and frame-driven
replans in the last stretch (controller.intent_selection, controller.terminal_replans)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pursuit_ocp import load_scenario, run_mission
from pursuit_ocp.mission import Foresight, Measurement, MeasurementHistory, candidates
from pursuit_ocp.testing import hard_mission

PERIOD = 0.4


def _watch(sc, law, n: int, noise: float, seed: int) -> Foresight:
    """A Foresight that watched ``n`` frames, one by one, of one obstacle moving by
    ``law(t) -> (2,)``, every PERIOD s with noise (a static target beside it)."""
    rng = np.random.default_rng(seed)
    history = MeasurementHistory(["o"])
    foresight = Foresight(sc, history)
    for k in range(n):
        t = k * PERIOD
        z = np.asarray(law(t), dtype=float) + rng.normal(0.0, noise, 2)
        target = Measurement(t, "target", "", np.zeros(2))
        history.collect([target, Measurement(t, "obstacle", "o", z)])
        foresight.update()
    return foresight


def _scenario(noise: float, selection: bool):
    sc = hard_mission(3)
    sc = dataclasses.replace(sc, robot=dataclasses.replace(sc.robot, camera_std=noise))
    ctl = dataclasses.replace(sc.controller, intent_selection=selection, sample_period=PERIOD)
    return dataclasses.replace(sc, controller=ctl)


def _error(law, noise: float, selection: bool, ahead: float, seeds=range(16)) -> float:
    """RMS error (m) of the obstacle's prediction ``ahead`` s past its 12th frame."""
    errors = []
    for seed in seeds:
        sc = _scenario(noise, selection)
        _, (pred,) = _watch(sc, law, 12, noise, seed).predictions()
        t = np.array([11 * PERIOD + ahead])
        errors.append(np.linalg.norm(pred(t)[0] - law(t[0])))
    return float(np.sqrt(np.mean(np.square(errors))))


def test_candidates_are_the_configured_predictor_first():
    sc = hard_mission(3)
    options = candidates(sc.controller)
    assert options[0] == sc.controller.intent
    assert [(o.method, o.degree) for o in options[1:]] == [
        ("least-squares", 1),
        ("least-squares", 2),
        ("arc", 1),
    ]
    off = dataclasses.replace(sc.controller, intent_selection=False)
    assert candidates(off) == (sc.controller.intent,)


def test_noisy_straight_motion_is_predicted_better_with_selection():
    """Through 5 cm of noise the paper's degree-2 polynomial amplifies noise; the line the
    selection falls back to is the least-variance unbiased predictor of straight motion."""

    def law(t):
        return np.array([0.6 * t, -0.3 * t])

    chosen, configured = _error(law, 0.05, True, 1.0), _error(law, 0.05, False, 1.0)
    assert chosen < 0.7 * configured
    # the line's own noise, ~ sigma sqrt(sum w^2) over 4 samples one second ahead, per axis
    assert chosen < 0.05 * 3.0


def test_exact_parabolic_motion_is_reproduced_with_selection():
    """Without noise, uniformly accelerating motion is a parabola: the selection must pick a
    degree-2 predictor, which reproduces it exactly within the guard (one sample period)."""

    def law(t):
        return np.array([0.2 * t + 0.05 * t**2, 1.0 - 0.1 * t**2])

    assert _error(law, 1e-9, True, 0.3, seeds=range(3)) < 1e-6


def test_a_turning_object_is_predicted_on_its_circle_with_selection():
    """An object turning at 25 deg/s at 0.4 m/s, seen through 1 cm of noise: 3 s ahead
    every line and parabola is far off its circle (the chord misses it by about
    R (1 - cos) terms, over 0.5 m), while the coordinated-turn predictor the selection
    picks stays on it: its error is the noise carried along the arc."""
    w, speed = np.deg2rad(25.0), 0.4
    radius = speed / w

    def law(t):
        return radius * np.array([np.sin(w * t), 1.0 - np.cos(w * t)])

    chosen = _error(law, 0.01, True, 3.0, seeds=range(6))
    configured = _error(law, 0.01, False, 3.0, seeds=range(6))
    assert configured > 0.5
    assert chosen < 0.2 * configured


def test_a_configured_arc_is_not_cut_to_a_line_by_plausible_intent():
    """``plausible_intent`` continues a polynomial of degree > 1 as a line past one sample
    period; the coordinated turn is bounded already, so configured with the default degree
    (2) it keeps turning: on an exact circle, 3 s ahead, it is exact."""
    w, speed = np.deg2rad(25.0), 0.4

    def law(t):
        return speed / w * np.array([np.sin(w * t), 1.0 - np.cos(w * t)])

    sc = _scenario(1e-9, False)
    intent = dataclasses.replace(sc.controller.intent, method="arc", window=8)
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, intent=intent))
    assert sc.controller.plausible_intent and intent.degree == 2
    _, (pred,) = _watch(sc, law, 12, 1e-9, 0).predictions()
    t = 11 * PERIOD + 3.0
    assert np.linalg.norm(pred(np.array([t]))[0] - law(t)) < 1e-6


def _frame_deliveries(sc, t_end: float) -> np.ndarray:
    k = np.arange(0, int(t_end / sc.controller.sample_period) + 2)
    return k * sc.controller.sample_period + sc.robot.camera_latency


@pytest.mark.parametrize("terminal", [True, False])
def test_replans_follow_the_frames_and_the_last_one_uses_the_last_usable_frame(terminal):
    sc = load_scenario("scenarios/ex3c-multiphase.yaml")
    ctl = dataclasses.replace(sc.controller, terminal_replans=terminal)
    sc = dataclasses.replace(sc, controller=ctl)
    mission = run_mission(sc)
    times = np.array([r["t"] for r in mission.replans])
    t_int, floor = sc.mission.t_int, ctl.min_horizon
    frames = _frame_deliveries(sc, t_int)
    on_frame = np.min(np.abs(times[1:, None] - frames[None, :]), axis=1) < 1e-6
    if terminal:
        assert on_frame.all()  # every replan after t = 0 runs on a frame just delivered
        usable = frames[t_int - frames >= floor - 1e-9]
        assert times[-1] == pytest.approx(usable[-1])  # and the last on the last usable one
    else:  # the period, except after a replan that missed its deadline without a converged
        # plan (nothing adopted, or a feasible iterate: log kind unconverged): a retry on a frame
        unconverged = {e.t for e in mission.log if e.kind == "unconverged"}
        later = [r for r in mission.replans if r["t"] > times[1] + 1e-9]
        for before, after in zip(later, later[1:]):
            gap = after["t"] - before["t"]
            if before["deadline"] and (before["fallback"] or before["t"] in unconverged):
                assert gap < ctl.replan_period and np.min(np.abs(after["t"] - frames)) < 1e-6
            else:
                assert gap == pytest.approx(ctl.replan_period)


def test_an_end_out_of_reach_is_pulled_onto_the_reachable_disk():
    """The plan's end moves along the line to the predicted end, to the distance a straight
    run at REACH_SHARE of the saturation speed covers by T_int; only the last END_BLEND s
    of the prediction change; an end within reach is left alone."""
    from pursuit_ocp.mission.recovery import END_BLEND, REACH_SHARE, reachable_terminal

    def target(t):
        t = np.atleast_1d(t)
        return np.column_stack([4.0 + 0.0 * t, 3.0 + 0.0 * t])  # 5 m from the origin

    notes: list = []
    moved = reachable_terminal(1.0, 3.0, np.zeros(2), target, 1.5, notes)
    reach = REACH_SHARE * 1.5 * 2.0
    assert moved(np.array([3.0]))[0] == pytest.approx(np.array([4.0, 3.0]) * reach / 5.0)
    assert moved(np.array([3.0 - END_BLEND - 0.1]))[0] == pytest.approx([4.0, 3.0])
    assert [n.kind for n in notes] == ["adjust"]
    assert reachable_terminal(0.0, 3.0, np.zeros(2), target, 2.0, notes) is target


def _staircase(t: float) -> np.ndarray:
    """0.8 m/s along x for 1.2 s, then along y for 1.2 s, and so on: every turn is a jump
    in velocity that no polynomial predictor foresees."""
    k = np.floor(t / 1.2)
    r = t - 1.2 * k
    x = np.ceil(k / 2) * 1.2 + (r if k % 2 == 0 else 0.0)
    y = np.floor(k / 2) * 1.2 + (r if k % 2 == 1 else 0.0)
    return 0.8 * np.array([x, y])


@pytest.mark.parametrize("calibrate", [True, False])
def test_calibrated_spread_covers_motion_the_predictors_cannot_foresee(calibrate):
    """Ground truth: the share of true positions 0.2-1.6 s past the 16th frame inside the
    chance radius. Calibrated on the object's own innovations (split-conformal) it is at
    least the nominal 1 - risk, less 2 points; the model's own spread falls far short."""
    from pursuit_ocp.mission.uncertainty import chance_radius

    sc = _scenario(0.02, True)
    sc = dataclasses.replace(
        sc, controller=dataclasses.replace(sc.controller, calibrate_spread=calibrate)
    )
    covered = []
    for seed in range(30):
        foresight = _watch(sc, _staircase, 16, 0.02, seed)
        _, (pred,) = foresight.predictions()
        (spread,) = foresight.spreads()
        tq = 15 * PERIOD + np.arange(0.2, 1.61, 0.2)
        err = np.hypot(*(pred(tq) - np.array([_staircase(x) for x in tq])).T)
        covered.extend(err <= chance_radius(spread(tq), sc.controller.risk))
    share = float(np.mean(covered))
    if calibrate:
        assert share >= 1.0 - sc.controller.risk - 0.02
    else:
        assert share < 0.8


@pytest.mark.parametrize("allowance", [0.0, 0.03, 0.1])
def test_plans_keep_the_tracking_allowance_on_top_of_each_margin(allowance):
    """Without the chance radius (risk null) a replan's margins are the nominal margins plus
    controller.tracking_allowance, exactly; with recovery off nothing gives way."""
    from pursuit_ocp.mission import replan_problem

    sc = hard_mission(5)
    ctl = dataclasses.replace(
        sc.controller, risk=None, tracking_allowance=allowance, recovery=False
    )
    sc = dataclasses.replace(sc, controller=ctl)
    far = [lambda t, o=o: np.asarray(o.motion.position(t)) + 50.0 for o in sc.obstacles]
    data, _ = replan_problem(
        sc, 0.0, np.array(sc.pursuer.start), sc.target.motion.position, tuple(far), max_speed=1.8
    )
    expected = np.array([o.margin for o in sc.obstacles]) + allowance
    assert np.allclose(data.margins, expected, atol=1e-12)


@pytest.mark.parametrize("recovery", [True, False])
def test_a_start_inside_a_margin_keeps_its_clearance_and_never_less(recovery):
    """The robot 0.2 m from a static obstacle of margin 0.4 m: with recovery the replan's
    margin is the clearance less RECOVERY_SLACK (no closer, never shrunk below it) and a
    `recovery` note says so; without, the nominal margin stands (no repair)."""
    from pursuit_ocp.mission import replan_problem
    from pursuit_ocp.mission.recovery import RECOVERY_SLACK

    sc = hard_mission(5)
    ctl = dataclasses.replace(sc.controller, risk=None, tracking_allowance=0.0, recovery=recovery)
    sc = dataclasses.replace(sc, controller=ctl, obstacles=sc.obstacles[:1])
    obs = dataclasses.replace(sc.obstacles[0], margin=0.4)
    sc = dataclasses.replace(sc, obstacles=(obs,))
    start = np.array(sc.pursuer.start)
    here = start + np.array([0.2, 0.0])

    def static(t):
        return np.tile(here, (np.atleast_1d(t).size, 1))

    data, notes = replan_problem(
        sc, 0.0, start, sc.target.motion.position, (static,), max_speed=1.8
    )
    if recovery:
        assert data.margins[0] == pytest.approx(0.2 - RECOVERY_SLACK)
        assert "recovery" in [n.kind for n in notes]
    else:
        assert data.margins[0] == pytest.approx(0.4)
        assert "recovery" not in [n.kind for n in notes]
