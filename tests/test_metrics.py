"""Closed-form checks of pursuit_ocp.evaluation (metrics, plan cost); a smoke test of plotting."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from pursuit_ocp.scenario.config import Mission, Obstacle, Pursuer, Scenario, Target, Weights
from pursuit_ocp.evaluation.cost import plan_cost, plan_cost_terms
from pursuit_ocp.evaluation.metrics import Metrics, compute_metrics, dense_time_grid
from pursuit_ocp.scenario.motion import Arc, Linear, Static
from pursuit_ocp.model.solution import Trajectory

CONTRACT_KEYS = {
    "rmste",
    "ce",
    "pv",
    "msm",
    "margin_violations",
    "final_miss",
    "intercepted",
    "t_intercept",
}


def make_scenario(
    target_motion,
    obstacles=(),
    *,
    t_int=4.0,
    v_max=2.0,
    w_d=0.0,
    w_v=1.0,
    w_b=0.8,
    intercept_radius=0.4,
):
    return Scenario(
        name="unit",
        mission=Mission(t_int=t_int, intercept_radius=intercept_radius),
        pursuer=Pursuer(start=(0.0, 0.0), v_max=v_max),
        weights=Weights(w_d=w_d, w_v=w_v, w_b=w_b),
        target=Target(motion=target_motion),
        obstacles=tuple(obstacles),
    )


def straight_line(L, T, n, *, piecewise=True, t0=0.0):
    t = np.linspace(t0, t0 + T, n)
    x = L * (t - t0) / T
    y = np.zeros(n)
    v = np.full(n, L / T)
    return Trajectory(t=t, x=x, y=y, v=v, theta=np.zeros(n), piecewise_constant_controls=piecewise)


# --------------------------------------------------------------------------- dense grid


def test_dense_grid_contains_samples_and_respects_step():
    t = np.array([0.0, 0.3, 1.0, 1.05, 3.0])
    g = dense_time_grid(t)
    assert np.all(np.diff(g) > 0)
    assert np.all(np.isin(t, g))
    assert np.max(np.diff(g)) <= 0.005 + 1e-12
    # at least 20 steps in the shortest interval
    assert np.sum((g > 1.0) & (g < 1.05)) >= 19
    g2 = dense_time_grid(t, samples_per_interval=3)
    assert g2.size == 4 * 3 + 1
    big = dense_time_grid(np.array([0.0, 1e4]))
    assert big.size <= 200_000


# --------------------------------------------------------------------------- metrics


@pytest.mark.parametrize("piecewise", [True, False])
def test_straight_line_to_static_target(piecewise):
    L, T = 3.0, 4.0
    sc = make_scenario(Static(start=(L, 0.0)))
    traj = straight_line(L, T, 11, piecewise=piecewise)
    m = compute_metrics(traj, sc)
    v = L / T
    assert m.ce == pytest.approx(v * v * T, rel=1e-12)
    assert m.pv == pytest.approx(v, rel=1e-12)
    # |p - p_tar| = L (1 - t/T): sqrt(mean) = L / sqrt(3); trapezoid error ~ h^2 / (4 T^2)
    assert m.rmste == pytest.approx(L / math.sqrt(3.0), rel=1e-6)
    fine = compute_metrics(traj, sc, dense_dt=1e-4)
    assert fine.rmste == pytest.approx(L / math.sqrt(3.0), rel=1e-9)
    assert m.final_miss == pytest.approx(0.0, abs=1e-12)
    assert m.intercepted is True
    assert m.t_intercept == pytest.approx(T)
    assert m.msm == {} and m.margin_violations == ()


def test_time_offset_and_miss():
    # A plan starting at t0 = 1 s stopping short of a static target by 1 m.
    L, T = 2.0, 2.0
    sc = make_scenario(Static(start=(L + 1.0, 0.0)), intercept_radius=0.4)
    traj = straight_line(L, T, 5, t0=1.0)
    m = compute_metrics(traj, sc)
    assert m.final_miss == pytest.approx(1.0, abs=1e-12)
    assert m.intercepted is False and m.t_intercept is None
    # distance 3 - t' (t' = 0..2): mean of (3 - t')^2 over [0, 2] = (27 - 1) / 6
    assert m.rmste == pytest.approx(math.sqrt(26.0 / 6.0), rel=1e-6)
    assert m.t_start == 1.0 and m.t_end == 3.0


def test_ce_polyline_speed():
    # v linear from a to b on one interval: integral v^2 = T (a^2 + ab + b^2) / 3.
    a, b, T = 0.5, 1.5, 2.0
    t = np.array([0.0, T])
    x = np.array([0.0, (a + b) / 2 * T])
    traj = Trajectory(t=t, x=x, y=np.zeros(2), v=np.array([a, b]), theta=np.zeros(2))
    m = compute_metrics(traj, make_scenario(Static(start=(x[-1], 0.0))))
    assert m.ce == pytest.approx(T * (a * a + a * b + b * b) / 3.0, rel=1e-12)
    assert m.pv == pytest.approx(b)
    held = Trajectory(
        t=t,
        x=x,
        y=np.zeros(2),
        v=np.array([1.0, 1.0]),
        theta=np.zeros(2),
        piecewise_constant_controls=True,
    )
    assert compute_metrics(held, make_scenario(Static(start=(x[-1], 0.0)))).ce == pytest.approx(T)


@pytest.mark.parametrize("spi", [None, 1, 3])
def test_msm_between_samples_matches_analytic(spi):
    # Pursuer p(t) = (t, 0) sampled coarsely; obstacle q(t) = (4, -2) + (-0.3, 0.7) t.
    T = 5.0
    t = np.array([0.0, 2.0, 5.0])
    traj = Trajectory(
        t=t,
        x=t.copy(),
        y=np.zeros(3),
        v=np.ones(3),
        theta=np.zeros(3),
        piecewise_constant_controls=True,
    )
    r0 = np.array([4.0, -2.0])
    w = np.array([-0.3 - 1.0, 0.7])  # relative velocity q' - p'
    t_star = -r0 @ w / (w @ w)
    d_star = float(np.linalg.norm(r0 + w * t_star))
    assert 2.0 < t_star < 5.0
    obstacles = [
        Obstacle(
            name="crosser",
            margin=d_star + 0.1,
            w_b=0.8,
            motion=Linear(start=tuple(r0), velocity=(-0.3, 0.7)),
        ),
        Obstacle(name="far", margin=0.5, w_b=0.8, motion=Static(start=(0.0, 10.0))),
    ]
    sc = make_scenario(Static(start=(T, 0.0)), obstacles, t_int=T, v_max=2.0)
    m = compute_metrics(traj, sc, samples_per_interval=spi)
    assert m.msm["crosser"] == pytest.approx(d_star, abs=1e-6)
    assert m.closest_approach["crosser"] == pytest.approx(t_star, abs=1e-5)
    assert m.msm["far"] == pytest.approx(math.hypot(0.0, 10.0), abs=1e-9)  # at t = 0
    assert m.margin_violations == ("crosser",)
    assert list(m.msm) == ["crosser", "far"]

    ok = make_scenario(
        Static(start=(T, 0.0)),
        [
            Obstacle(
                name="crosser",
                margin=d_star - 1e-3,
                w_b=0.8,
                motion=Linear(start=tuple(r0), velocity=(-0.3, 0.7)),
            )
        ],
        t_int=T,
    )
    assert compute_metrics(traj, ok, samples_per_interval=spi).margin_violations == ()


def test_msm_at_polyline_corner():
    # The minimum sits at the corner of the polyline (a sample), obstacle static.
    t = np.array([0.0, 1.0, 2.0])
    traj = Trajectory(
        t=t,
        x=np.array([0.0, 1.0, 2.0]),
        y=np.array([0.0, 1.0, 0.0]),
        v=np.full(3, math.sqrt(2)),
        theta=np.zeros(3),
    )
    obs = Obstacle(name="o", margin=0.5, w_b=1.0, motion=Static(start=(1.0, 2.0)))
    m = compute_metrics(traj, make_scenario(Static(start=(2.0, 0.0)), [obs], t_int=2.0))
    assert m.msm["o"] == pytest.approx(1.0, abs=1e-9)
    assert m.closest_approach["o"] == pytest.approx(1.0, abs=1e-6)


def test_metrics_frozen_and_to_dict():
    obs = Obstacle(name="o", margin=0.5, w_b=1.0, motion=Static(start=(1.0, 2.0)))
    sc = make_scenario(Static(start=(3.0, 0.0)), [obs])
    m = compute_metrics(straight_line(3.0, 4.0, 5), sc)
    d = m.to_dict()
    assert set(d) == CONTRACT_KEYS
    json.dumps(d)  # plain types only
    assert type(d["rmste"]) is float and type(d["intercepted"]) is bool
    assert isinstance(d["margin_violations"], list) and isinstance(d["msm"], dict)
    assert d["msm"] == {"o": pytest.approx(2.0)}
    with pytest.raises(Exception):
        m.rmste = 0.0
    with pytest.raises(TypeError):
        m.msm["o"] = 0.0
    assert isinstance(m, Metrics) and m.msm_dict == {"o": pytest.approx(2.0)}


# --------------------------------------------------------------------------- plan_cost


def test_plan_cost_velocity_term_only():
    L, T, v_max, w_v = 3.0, 4.0, 2.0, 1.3
    sc = make_scenario(Static(start=(L, 0.0)), t_int=T, v_max=v_max, w_d=0.0, w_v=w_v)
    t = np.linspace(0.0, T, 17)
    J = plan_cost(t, L * t / T, np.zeros_like(t), sc)
    assert J == pytest.approx(-w_v * T * math.log(v_max - L / T), rel=1e-10)
    # v_max / weights overrides
    J2 = plan_cost(
        t, L * t / T, np.zeros_like(t), sc, v_max=1.0, weights=Weights(w_d=0.0, w_v=2.0, w_b=0.0)
    )
    assert J2 == pytest.approx(-2.0 * T * math.log(1.0 - L / T), rel=1e-10)


def test_plan_cost_tracking_closed_form():
    L, T, v_max, w_v, w_d = 3.0, 4.0, 2.0, 1.0, 0.7
    sc = make_scenario(Static(start=(L, 0.0)), t_int=T, v_max=v_max, w_d=w_d, w_v=w_v)
    t = np.array([0.0, 0.5, 1.7, 3.1, 4.0])  # non-uniform nodes, same line
    terms = plan_cost_terms(t, L * t / T, np.zeros_like(t), sc)
    assert terms["tracking"] == pytest.approx(w_d * L * L * T / 3.0, rel=1e-9)
    expected = -w_v * T * math.log(v_max - L / T) + w_d * L * L * T / 3.0
    assert terms["total"] == pytest.approx(expected, rel=1e-9)
    assert plan_cost(t, L * t / T, np.zeros_like(t), sc) == terms["total"]


def test_plan_cost_tracking_moving_target_against_quad():
    # Curved target (arc) and a kinked plan: compare with adaptive quadrature.
    target = Arc(start=(2.0, 1.0), speed=0.6, heading=0.3, turn_rate=0.4)
    sc = make_scenario(target, t_int=3.0, v_max=3.0, w_d=0.9, w_v=0.0)
    t = np.array([0.0, 1.2, 3.0])
    x = np.array([0.0, 1.0, 2.5])
    y = np.array([0.0, 1.5, 1.8])

    def integrand(s):
        px, py = np.interp(s, t, x), np.interp(s, t, y)
        q = target.position(np.array([s]))[0]
        return 0.9 * ((px - q[0]) ** 2 + (py - q[1]) ** 2)

    ref = sum(quad(integrand, a, b, epsabs=1e-14, epsrel=1e-13)[0] for a, b in zip(t[:-1], t[1:]))
    assert plan_cost(t, x, y, sc) == pytest.approx(ref, rel=1e-10)


def test_plan_cost_barrier_against_quad():
    L, T, v_max, w_v, w_b, margin = 3.0, 4.0, 2.0, 1.0, 0.8, 0.5
    obs = Obstacle(name="rock", margin=margin, w_b=w_b, motion=Static(start=(L / 2, 0.9)))
    sc = make_scenario(Static(start=(L, 0.0)), [obs], t_int=T, v_max=v_max, w_d=0.0, w_v=w_v)
    t = np.linspace(0.0, T, 6)
    x, y = L * t / T, np.zeros_like(t)

    def barrier(s):
        px = L * s / T
        return -w_b * math.log((px - L / 2) ** 2 + 0.9**2 - margin**2)

    ref = quad(barrier, 0.0, T, epsabs=1e-14, epsrel=1e-13, points=[T / 2])[0]
    terms = plan_cost_terms(t, x, y, sc)
    assert terms["barrier"]["rock"] == pytest.approx(ref, rel=1e-10)
    assert terms["total"] == pytest.approx(ref - w_v * T * math.log(v_max - L / T), rel=1e-10)
    # per-obstacle override of w_b
    terms2 = plan_cost_terms(t, x, y, sc, obstacle_w_b=[2 * w_b])
    assert terms2["barrier"]["rock"] == pytest.approx(2 * ref, rel=1e-12)


def test_plan_cost_barrier_moving_obstacle_against_quad():
    obs = Obstacle(
        name="crosser", margin=0.4, w_b=0.6, motion=Linear(start=(2.0, -1.5), velocity=(0.0, 0.5))
    )
    sc = make_scenario(Static(start=(4.0, 0.0)), [obs], t_int=4.0, v_max=2.0, w_d=0.0, w_v=0.0)
    t = np.array([0.0, 1.0, 2.5, 4.0])
    x = np.array([0.0, 1.2, 2.6, 4.0])
    y = np.array([0.0, 0.6, 0.4, 0.0])

    def barrier(s):
        q = obs.motion.position(np.array([s]))[0]
        d2 = (np.interp(s, t, x) - q[0]) ** 2 + (np.interp(s, t, y) - q[1]) ** 2
        return -0.6 * math.log(d2 - 0.4**2)

    ref = sum(quad(barrier, a, b, epsabs=1e-14, epsrel=1e-13)[0] for a, b in zip(t[:-1], t[1:]))
    assert plan_cost(t, x, y, sc) == pytest.approx(ref, rel=1e-9)


def test_plan_cost_infeasible_is_inf():
    L, T = 3.0, 4.0
    sc = make_scenario(Static(start=(L, 0.0)), t_int=T, v_max=0.75)  # v = L/T = v_max
    t = np.linspace(0.0, T, 5)
    assert plan_cost(t, L * t / T, np.zeros_like(t), sc) == math.inf
    obs = Obstacle(name="rock", margin=0.5, w_b=1.0, motion=Static(start=(L / 2, 0.1)))
    sc2 = make_scenario(Static(start=(L, 0.0)), [obs], t_int=T, v_max=2.0)
    terms = plan_cost_terms(t, L * t / T, np.zeros_like(t), sc2)
    assert terms["total"] == math.inf and terms["feasible"] is False
    with pytest.raises(ValueError):
        plan_cost(np.array([0.0, 0.0]), np.zeros(2), np.zeros(2), sc)


# --------------------------------------------------------------------------- plotting


def test_plot_plan_writes_png(tmp_path):
    from pursuit_ocp.plotting import plot_plan

    obs = Obstacle(
        name="crosser",
        margin=0.5,
        w_b=0.8,
        radius=0.2,
        motion=Linear(start=(1.5, -1.0), velocity=(0.0, 0.5)),
    )
    sc = make_scenario(Linear(start=(3.0, 0.0), velocity=(0.1, 0.1)), [obs], t_int=4.0)
    t = np.linspace(0.0, 4.0, 21)
    x = 3.4 * t / 4.0
    y = 0.4 * t / 4.0 + 0.3 * np.sin(np.pi * t / 4.0)
    v = np.append(np.hypot(np.diff(x), np.diff(y)) / np.diff(t), 0.0)
    v[-1] = v[-2]
    traj = Trajectory(t=t, x=x, y=y, v=v, theta=np.zeros_like(t), piecewise_constant_controls=True)
    other = straight_line(3.4, 4.0, 9, piecewise=False)
    m = compute_metrics(traj, sc)
    out = plot_plan(
        sc, traj, m, tmp_path / "sub" / "plan.png", extra_trajectories=[("line", other)]
    )
    assert out == tmp_path / "sub" / "plan.png"
    data = out.read_bytes()
    assert len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"
    out2 = plot_plan(sc, traj, None, tmp_path / "b.png", title="t")
    assert out2.stat().st_size > 1000


def test_importing_metrics_does_not_import_matplotlib():
    import subprocess
    import sys

    code = (
        "import sys, pursuit_ocp.evaluation.metrics, pursuit_ocp.plotting; "
        "sys.exit(1 if 'matplotlib' in sys.modules else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
