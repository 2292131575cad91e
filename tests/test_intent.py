"""Predictors of pursuit_ocp.mission.intent against motion known in closed form."""

import math

import numpy as np
import pytest

from pursuit_ocp.scenario.config import IntentConfig
from pursuit_ocp.mission.intent import (
    Prediction,
    arc_prediction,
    turn_matrix,
    clamp,
    horner,
    kalman_prediction,
    least_squares_prediction,
    neville,
    neville_prediction,
    predict,
)

POLYNOMIAL = {"neville": neville_prediction, "least-squares": least_squares_prediction}


def poly_motion(degree, seed=0):
    """A random planar polynomial p(t) of exactly ``degree`` (coefficients O(1))."""
    coef = np.random.default_rng(seed).normal(size=(degree + 1, 2))
    coef[-1] += 1.0  # keep the leading term away from 0
    return lambda t: np.stack(
        [np.polyval(coef[::-1, j], np.asarray(t, float)) for j in range(2)], axis=-1
    )


@pytest.mark.parametrize("method", sorted(POLYNOMIAL))
@pytest.mark.parametrize("degree", [0, 1, 2, 3, 4])
def test_polynomial_predictor_is_exact_for_motion_up_to_its_degree(method, degree):
    t = 0.4 * np.arange(9)
    tq = np.linspace(-1.0, 12.0, 37)  # back into and far beyond the data
    for motion_degree in range(degree + 1):
        p = poly_motion(motion_degree, seed=10 * degree + motion_degree)
        pred = POLYNOMIAL[method](t, p(t), degree=degree, window=9, horizon=math.inf)
        scale = 1.0 + np.max(np.abs(p(tq)))
        assert np.max(np.abs(pred(tq) - p(tq))) <= 1e-9 * scale
        # within the guard horizon the guarded predictor is the same polynomial
        guarded = POLYNOMIAL[method](t, p(t), degree=degree, window=9, horizon=1.5)
        near = tq[(tq >= t[0] - 1.5) & (tq <= t[-1] + 1.5)]
        assert np.max(np.abs(guarded(near) - p(near))) <= 1e-9 * scale


def test_kalman_is_exact_for_straight_constant_velocity_motion():
    t = 0.4 * np.arange(10)
    p = poly_motion(1, seed=3)
    pred = kalman_prediction(t, p(t), process_noise=0.3, measurement_noise=0.05)
    tq = np.linspace(0.0, 20.0, 41)
    assert np.max(np.abs(pred(tq) - p(tq))) <= 1e-9 * (1 + np.max(np.abs(p(tq))))


def test_neville_matches_the_interpolating_polynomial_and_its_derivative():
    rng = np.random.default_rng(1)
    tn = np.sort(rng.uniform(-2, 2, 5)) + np.arange(5)
    yn = rng.normal(size=(5, 2))
    tq = np.linspace(-3, 8, 23)
    val, rate = neville(tn, yn, tq, derivative=True)
    for j in range(2):
        c = np.polyfit(tn, yn[:, j], 4)
        np.testing.assert_allclose(val[:, j], np.polyval(c, tq), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(rate[:, j], np.polyval(np.polyder(c), tq), rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(neville(tn, yn, tn), yn, atol=1e-12)


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_neville_prediction_is_the_recursion_on_noisy_samples(degree):
    # the predictor evaluates its nodes' polynomial in monomial form: the same values
    # and rates as Neville's recursion through those nodes, inside the guard
    rng = np.random.default_rng(degree)
    t = 0.1 * np.arange(7) + 3.0
    z = np.column_stack([0.4 * t, np.sin(t)]) + rng.normal(0.0, 0.03, (7, 2))
    pred = neville_prediction(t, z, degree=degree, window=4, horizon=1.0)
    idx = np.unique(np.floor(np.linspace(3, 6, degree + 1) + 0.5).astype(int))
    tq = np.linspace(t[3] - 1.0, t[-1] + 1.0, 41)
    val, rate = neville(t[idx], z[idx], tq, derivative=True)
    np.testing.assert_allclose(pred(tq), val, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pred.velocity(tq), rate, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("method", ["neville", "least-squares", "kalman"])
def test_few_samples_clamp_the_degree(method):
    cfg = IntentConfig(method=method, degree=3, window=6)
    one = predict([2.0], [[1.0, -1.0]], cfg)
    np.testing.assert_allclose(one(np.array([2.0, 5.0, 50.0])), [[1.0, -1.0]] * 3)
    two = predict([0.0, 0.5], [[0.0, 0.0], [0.5, 1.0]], cfg)  # (1, 2) m/s
    np.testing.assert_allclose(two(np.array([1.0, 3.0])), [[1.0, 2.0], [3.0, 6.0]], atol=1e-12)
    assert isinstance(two, Prediction) and two.t_last == 0.5


def test_guard_continues_linearly_from_the_polynomial_state_at_the_horizon():
    t = 0.4 * np.arange(6)
    p = poly_motion(3, seed=7)
    H = 1.0
    pred = neville_prediction(t, p(t), degree=3, window=6, horizon=H)
    t_h = t[-1] + H
    val_h, rate_h = neville(t, p(t), np.array([t_h]), derivative=True)
    far = np.array([t_h + 1.0, t_h + 10.0, t_h + 100.0])
    np.testing.assert_allclose(pred(far), val_h + np.outer(far - t_h, rate_h[0]), rtol=1e-9)
    # and far-out errors grow linearly, not cubically
    assert np.all(np.isfinite(pred(np.array([1e4]))))
    np.testing.assert_allclose(pred.velocity(far), np.tile(rate_h, (3, 1)), rtol=1e-9)


def test_window_limits_the_history_and_noise_is_smoothed_by_least_squares():
    rng = np.random.default_rng(0)
    t = 0.4 * np.arange(40)
    p_true = np.column_stack([0.3 * t, 0.1 * t])
    z = p_true + rng.normal(0, 0.02, p_true.shape)
    tq = t[-1] + np.array([2.0])
    err = {}
    for name, kw in (
        ("neville", {"degree": 1, "window": 2}),
        ("least-squares", {"degree": 1, "window": 20}),
    ):
        pred = POLYNOMIAL[name](t, z, horizon=5.0, **kw)
        err[name] = float(np.hypot(*(pred(tq) - (p_true[-1] + np.array([0.3, 0.1]) * 2.0))[0]))
    assert err["least-squares"] < 0.05
    # a window of 2 uses only the last two samples
    pred = neville_prediction(t, z, degree=1, window=2, horizon=5.0)
    np.testing.assert_allclose(pred(t[-2:]), z[-2:], atol=1e-12)


def test_scalar_time_and_validation():
    pred = neville_prediction([0.0, 1.0, 2.0], [[0, 0], [1, 1], [4, 4]], degree=2, window=3)
    assert pred(1.5).shape == (2,)
    with pytest.raises(ValueError):
        neville_prediction([0.0, 0.0], [[0, 0], [1, 1]])
    with pytest.raises(ValueError):
        kalman_prediction([], np.zeros((0, 2)))


def test_a_remembered_answer_is_the_fresh_one_and_callers_cannot_change_it():
    t = 0.1 * np.arange(6)
    p = np.column_stack([np.sin(t), t**2])
    tq = np.linspace(0.0, 3.0, 41)
    pred = least_squares_prediction(t, p, degree=2, window=6)
    first = pred(tq)
    first[:] = np.nan  # a caller scribbling on its answer
    again = pred(tq)  # from the memo
    fresh = least_squares_prediction(t, p, degree=2, window=6)(tq)  # its own, empty memo
    assert np.array_equal(again, fresh)  # bit for bit
    assert np.array_equal(pred(tq[8]), fresh[8])  # a scalar query: one row
    for k in range(12):  # more queries than the memo holds: answers stay right
        s = tq + 0.01 * k
        assert np.array_equal(pred(s), least_squares_prediction(t, p, degree=2, window=6)(s))


def test_horner_and_clamp_are_numpys_values_bit_for_bit():
    rng = np.random.default_rng(5)
    s = rng.normal(size=57) * 3.0
    for k, d in ((1, 2), (2, 2), (3, 2), (4, 6)):
        coef = rng.normal(size=(k, d))
        assert np.array_equal(horner(s, coef), np.polynomial.polynomial.polyval(s, coef).T)
    assert np.array_equal(clamp(s, -1.0, 2.5), np.clip(s, -1.0, 2.5))
    assert np.array_equal(clamp(s, -np.inf, np.inf), s)


@pytest.mark.parametrize("turn_deg_s", [25.0, -40.0, 90.0])
def test_arc_reproduces_a_coordinated_turn_far_ahead(turn_deg_s):
    """Constant speed and turn rate: p(t) = c + R (sin(w t + phi), -cos(w t + phi)). Fitted
    to 8 exact samples it is reproduced exactly, position and velocity, however far ahead
    (here up to two full turns at 90 deg/s), with irregular sampling too."""
    w, speed, phi = np.deg2rad(turn_deg_s), 0.6, 0.7
    centre = np.array([1.0, -2.0])

    def law(t):
        a = w * np.asarray(t) + phi
        return centre + speed / w * np.stack([np.sin(a), -np.cos(a)], -1)

    def velocity(t):
        a = w * np.asarray(t) + phi
        return speed * np.stack([np.cos(a), np.sin(a)], -1)

    times = np.cumsum(np.random.default_rng(1).uniform(0.05, 0.15, 8))
    pred = arc_prediction(times, law(times), window=8)
    ahead = times[-1] + np.array([0.0, 0.5, 3.0, 8.0])
    np.testing.assert_allclose(pred(ahead), law(ahead), atol=1e-9)
    np.testing.assert_allclose(pred.velocity(ahead), velocity(ahead), atol=1e-9)
    assert pred.method == "arc"


def test_arc_of_straight_motion_is_the_least_squares_line():
    """No turn: the fit is the least-squares line (the same estimate, to rounding)."""
    times = np.cumsum(np.random.default_rng(2).uniform(0.05, 0.15, 8))
    exact = np.c_[0.3 * times, 0.1 - 0.2 * times]
    tq = times[-1] + np.array([0.0, 0.8, 5.0])
    np.testing.assert_allclose(
        arc_prediction(times, exact, window=8)(tq),
        least_squares_prediction(times, exact, degree=1, window=8, horizon=np.inf)(tq),
        atol=1e-12,
    )


def test_turn_matrix_closed_forms():
    """M(tau) v0 is the displacement at constant speed and turn rate: a straight line
    without a turn, a half circle of diameter 2|v0|/w after pi/w, a quarter after pi/2w."""
    tau = np.array([0.0, 0.3, 2.0])
    np.testing.assert_allclose(turn_matrix(0.0, tau), tau[:, None, None] * np.eye(2))
    w = 0.5
    half, quarter = turn_matrix(w, np.array([np.pi / w, 0.5 * np.pi / w]))
    np.testing.assert_allclose(half @ [1.0, 0.0], [0.0, 2.0 / w], atol=1e-12)
    np.testing.assert_allclose(quarter @ [1.0, 0.0], [1.0 / w, 1.0 / w], atol=1e-12)


def test_arc_needs_planar_positions():
    with pytest.raises(ValueError, match=r"\(k, 2\) positions"):
        arc_prediction(np.arange(4.0), np.zeros((4, 3)))


def test_arc_with_few_samples_is_a_line_or_static():
    assert arc_prediction([0.0], [[1.0, 2.0]]).method == "least-squares"
    two = arc_prediction([0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]])
    np.testing.assert_allclose(two(np.array([3.0])), [[3.0, 3.0]])
