"""Intent: predicted trajectories of target and obstacles from measured histories.

A predictor turns one object's measurement history -- capture times ``(k,)``
(s) and positions ``(k, 2)`` (m; any ``(k, d)`` works the same, column by
column) -- into a :class:`Prediction`, a callable
``t (n,) -> (n, 2)`` that the planner reads exactly like a motion law
(:data:`pursuit_ocp.model.problem.TrajectoryFn`). Four predictors:

* :func:`neville_prediction` -- the paper's choice (Sec. 3.2, App. B): the
  interpolating polynomial through ``degree + 1`` samples spread over the
  last ``window`` samples (Neville--Aitken's :func:`neville`; fitted once, evaluated by
  Horner's rule: a prediction is evaluated thousands of times a mission).
* :func:`least_squares_prediction` -- a least-squares polynomial of
  ``degree`` fitted to the last ``window`` samples (smooths noise).
* :func:`kalman_prediction` -- a constant-velocity Kalman filter over the
  whole history, extrapolated at its final velocity.
* :func:`arc_prediction` -- a coordinated turn (constant speed and turn rate) fitted
  to the last ``window`` samples: bounded at any look-ahead, exact on a circle, and the
  least-squares line when the object does not turn (positions must be ``(k, 2)``).

Guards against polynomial blow-up (documented behaviour):

* the degree is clamped to ``min(degree, n_samples - 1)``: one sample gives
  a static prediction, two a straight line;
* beyond ``horizon`` seconds past the last sample (and before the first)
  the polynomial is not used: the prediction continues *linearly* from the
  polynomial's position and velocity at ``t_last + horizon``. Far-out
  extrapolation of a degree >= 2 polynomial grows like ``t^degree`` with a
  noise-amplified leading coefficient; the linear continuation keeps the
  error at most linear in the look-ahead. ``horizon=inf`` disables it.

Within its guard horizon a polynomial predictor reproduces polynomial motion
of degree <= ``degree`` exactly (to rounding); the Kalman filter, started
from two points, reproduces straight constant-velocity motion exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray
from ..scenario import registry
from ..scenario.config import IntentConfig
from .polynomials import clamp, horner, neville

__all__ = [
    "Prediction",
    "neville",
    "neville_prediction",
    "least_squares_prediction",
    "kalman_prediction",
    "arc_prediction",
    "turn_matrix",
    "predict",
    "PREDICTORS",
    "BOUNDED",
]

#: ``t (n,) -> (positions (n, 2), velocities (n, 2))``: what a predictor evaluates.
_Evaluate = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


def guarded(
    evaluate: _Evaluate, tq: FloatArray, lo: float, hi: float
) -> tuple[FloatArray, FloatArray]:
    """Positions and velocities (n, d) at times ``tq`` (n,) of ``evaluate`` inside
    ``[lo, hi]``, continued linearly from the nearer end outside it (the extrapolation
    guard), s -> m, m/s."""
    inside = clamp(tq, lo, hi)
    p, v = evaluate(inside)
    return p + v * (tq - inside)[:, None], v


#: How many answers a :class:`Prediction` remembers.
MEMO_SIZE = 8


@dataclass(frozen=True)
class Prediction:
    """A predicted trajectory ``t (n,) -> (n, 2)`` (s -> m).

    Inside ``[t_lo, t_hi]`` it is ``evaluate``; outside it continues linearly
    from the state at the nearer end (the extrapolation guard).

    Attributes
    ----------
    evaluate : callable
        ``t (n,) -> (positions (n, 2), velocities (n, 2))``.
    t_lo, t_hi : float
        Where the guard takes over, s (may be infinite).
    method : str
        Which predictor made it.
    t_last : float
        Capture time of the newest sample used, s.
    n_samples : int
        How many samples it was made from.

    Notes
    -----
    A prediction is immutable, and a replan asks it for the same times several times
    (the target end above all): the last :data:`MEMO_SIZE` answers are remembered, by
    the exact bytes of the query, and returned as copies (the same values, bit for bit).
    """

    evaluate: _Evaluate
    t_lo: float
    t_hi: float
    method: str
    t_last: float
    n_samples: int
    _memo: dict[tuple[tuple[int, ...], bytes], FloatArray] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __call__(self, t: npt.ArrayLike) -> FloatArray:
        """Predicted positions at times ``t`` (n,), shape (n, 2) ((2,) for a scalar), m."""
        t = np.asarray(t, dtype=float)
        key = (t.shape, t.tobytes())
        out = self._memo.get(key)
        if out is None:
            out = np.asarray(guarded(self.evaluate, np.atleast_1d(t), self.t_lo, self.t_hi)[0])
            if len(self._memo) >= MEMO_SIZE:
                self._memo.clear()  # (one call: safe while a planner thread reads too)
            self._memo[key] = out
        answer: FloatArray = out[0].copy() if t.ndim == 0 else out.copy()
        return answer

    def velocity(self, t: npt.ArrayLike) -> FloatArray:
        """Predicted velocities at ``t`` (n,), shape (n, 2), m/s."""
        return guarded(
            self.evaluate, np.atleast_1d(np.asarray(t, dtype=float)), self.t_lo, self.t_hi
        )[1]


def _history(times: npt.ArrayLike, positions: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    t = np.asarray(times, dtype=float).ravel()
    p = np.asarray(positions, dtype=float)
    p = p.reshape(-1, 2) if p.ndim < 2 else p  # (k, d): any d; positions have d = 2
    if t.size == 0 or t.size != p.shape[0]:
        raise ValueError(f"need k >= 1 times and (k, 2) positions, got {t.shape}, {p.shape}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("measurement times must be strictly increasing")
    return t, p


def _static(t: FloatArray, p: FloatArray, method: str) -> Prediction:
    p0 = p[-1].copy()
    return Prediction(
        lambda tq: (np.tile(p0, (tq.size, 1)), np.zeros((tq.size, p0.size))),
        -math.inf,
        math.inf,
        method,
        float(t[-1]),
        t.size,
    )


def _guarded(evaluate: _Evaluate, t: FloatArray, horizon: float, method: str, n: int) -> Prediction:
    return Prediction(
        evaluate, float(t[0]) - horizon, float(t[-1]) + horizon, method, float(t[-1]), n
    )


def neville_prediction(
    times: npt.ArrayLike,
    positions: npt.ArrayLike,
    *,
    degree: int = 2,
    window: int = 4,
    horizon: float = 1.0,
) -> Prediction:
    """Neville--Aitken polynomial extrapolation (the paper's intent estimator).

    The nodes are ``min(degree, k - 1) + 1`` samples spread evenly (by index)
    over the last ``window`` samples, always including the newest and the
    oldest of the window: a longer baseline for the same degree amplifies
    measurement noise less.

    Parameters
    ----------
    times : array_like, shape (k,)
        Strictly increasing capture times, s.
    positions : array_like, shape (k, 2)
        Measured positions, m.
    degree : int
        Polynomial degree (clamped to ``k - 1``).
    window : int
        How many of the newest samples the nodes are chosen from (>= degree + 1).
    horizon : float
        Guard horizon past the newest sample, s (see the module docstring).

    Returns
    -------
    Prediction
    """
    t, p = _history(times, positions)
    t, p = t[-window:], p[-window:]
    d = min(int(degree), t.size - 1)
    if d == 0:
        return _static(t, p, "neville")
    idx = np.unique(np.floor(np.linspace(0, t.size - 1, d + 1) + 0.5).astype(int))
    return _guarded(_fitted(t[idx], p[idx], d, t[-1], 1.0), t, horizon, "neville", t.size)


def least_squares_prediction(
    times: npt.ArrayLike,
    positions: npt.ArrayLike,
    *,
    degree: int = 2,
    window: int = 8,
    horizon: float = 1.0,
) -> Prediction:
    """Least-squares polynomial of ``min(degree, k - 1)`` over the last ``window`` samples.

    Parameters and return as :func:`neville_prediction`; time is centred and
    scaled over the window before fitting, for conditioning.
    """
    t, p = _history(times, positions)
    t, p = t[-window:], p[-window:]
    d = min(int(degree), t.size - 1)
    if d == 0:
        return _static(t, p, "least-squares")
    centre, scale = 0.5 * (t[0] + t[-1]), max(0.5 * (t[-1] - t[0]), 1e-12)
    return _guarded(_fitted(t, p, d, centre, scale), t, horizon, "least-squares", t.size)


def _fitted(t: FloatArray, y: FloatArray, degree: int, centre: float, scale: float) -> _Evaluate:
    """``evaluate`` of the least-squares polynomial of ``degree`` (exact through degree + 1
    nodes) through ``y`` (k, d) at ``t`` (k,) s, in the time ``(t - centre) / scale``."""
    P = np.polynomial.polynomial
    coef = np.asarray(P.polyfit((t - centre) / scale, y, degree), dtype=float)  # (degree+1, d)
    dcoef = np.asarray(P.polyder(coef) / scale, dtype=float)

    def evaluate(tq: FloatArray) -> tuple[FloatArray, FloatArray]:
        s = (tq - centre) / scale
        return horner(s, coef), horner(s, dcoef)

    return evaluate


def kalman_prediction(
    times: npt.ArrayLike,
    positions: npt.ArrayLike,
    *,
    process_noise: float = 0.05,
    measurement_noise: float = 0.01,
) -> Prediction:
    """Constant-velocity Kalman filter over the whole history.

    State ``(p, v)`` per axis; process noise is white acceleration of power
    spectral density ``process_noise`` (m^2/s^3), measurement noise has std
    ``measurement_noise`` (m). The filter starts from the first two samples
    (two-point initialisation, so straight constant-velocity motion is
    reproduced exactly) and predicts ``p_k + v_k (t - t_k)`` from the last
    update. One sample gives a static prediction.

    Parameters
    ----------
    times : array_like, shape (k,)
        Strictly increasing capture times, s.
    positions : array_like, shape (k, 2)
        Measured positions, m.
    process_noise, measurement_noise : float
        See above.

    Returns
    -------
    Prediction
        Linear for all t (no guard is needed).
    """
    t, z = _history(times, positions)
    if t.size == 1:
        return _static(t, z, "kalman")
    q, r = float(process_noise), float(measurement_noise) ** 2
    dt0 = t[1] - t[0]
    x = np.vstack([z[1], (z[1] - z[0]) / dt0])  # (2 [p, v], 2 axes)
    P = np.array([[r, r / dt0], [r / dt0, 2 * r / dt0**2]])  # same for both axes
    H = np.array([1.0, 0.0])
    for k in range(2, t.size):
        dt = t[k] - t[k - 1]
        F = np.array([[1.0, dt], [0.0, 1.0]])
        Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        x = F @ x
        P = F @ P @ F.T + Q
        S = H @ P @ H + r
        K = P @ H / S  # (2,)
        x = x + np.outer(K, z[k] - x[0])
        P = P - np.outer(K, H @ P)
    p_k, v_k, t_k = x[0].copy(), x[1].copy(), t[-1]

    def evaluate(tq: FloatArray) -> tuple[FloatArray, FloatArray]:
        return p_k + np.outer(tq - t_k, v_k), np.tile(v_k, (tq.size, 1))

    return Prediction(evaluate, -math.inf, math.inf, "kalman", float(t_k), t.size)


def turn_matrix(omega: float, tau: FloatArray) -> FloatArray:
    """``M(tau)`` (n, 2, 2) with ``p(tau) = p0 + M(tau) v0`` for motion at constant speed
    and turn rate ``omega`` (rad/s) from position ``p0`` and velocity ``v0`` at tau = 0:
    ``[[sin(w tau), cos(w tau) - 1], [1 - cos(w tau), sin(w tau)]] / w``, written with
    ``sinc`` so that ``omega = 0`` is the straight line ``tau I`` (s)."""
    x = omega * tau
    along = tau * np.sinc(x / np.pi)  # sin(x) / omega
    across = 0.5 * x * tau * np.sinc(x / (2.0 * np.pi)) ** 2  # (1 - cos x) / omega
    return np.stack([np.stack([along, -across], -1), np.stack([across, along], -1)], -2)


def arc_prediction(
    times: npt.ArrayLike,
    positions: npt.ArrayLike,
    *,
    degree: int = 1,
    window: int = 8,
    horizon: float = 1.0,
) -> Prediction:
    """Constant speed and turn rate (a coordinated turn), fitted to the last ``window``
    samples; a straight line when the turn rate is 0.

    The turn rate is the least-squares slope of the chords' headings over their mid-times,
    each chord joining a sample to the one half a window later (a chord of a circular arc
    flown at constant speed is parallel to the velocity at its mid-time, so this is exact
    on such an arc; the long chords keep the noise of the headings small). Given the turn
    rate the positions are linear in the position and velocity at the newest sample
    (:func:`turn_matrix`): those are the least-squares solution. The prediction turns at
    that rate for ever: it stays on its circle, bounded however far ahead it is asked.

    Parameters
    ----------
    times : array_like, shape (k,)
        Strictly increasing capture times, s.
    positions : array_like, shape (k, 2)
        Measured positions, m.
    degree : int
        Not used (the motion model is fixed; kept for :func:`predict`'s common call).
    window : int
        How many of the newest samples are fitted.
    horizon : float
        Before the window's first sample less this, s, the prediction continues linearly.

    Returns
    -------
    Prediction
        Method ``'arc'``; with fewer than 3 samples the least-squares line (or static).

    Raises
    ------
    ValueError
        If ``positions`` are not planar, (k, 2).
    """
    t, p = _history(times, positions)
    if p.shape[1] != 2:  # a turn is planar: (k, d) columns have no heading
        raise ValueError(f"arc_prediction needs (k, 2) positions, got {p.shape}")
    t, p = t[-window:], p[-window:]
    if t.size < 3:
        return least_squares_prediction(t, p, degree=1, window=window, horizon=horizon)
    lag = t.size // 2
    chord = p[lag:] - p[:-lag]
    heading = np.unwrap(np.arctan2(chord[:, 1], chord[:, 0]))
    mid = 0.5 * (t[lag:] + t[:-lag])
    omega = float(np.polyfit(mid - mid.mean(), heading, 1)[0]) if mid.size > 1 else 0.0
    k, t_k = t.size, float(t[-1])
    A = np.zeros((2 * k, 4))
    A[0::2, 0] = A[1::2, 1] = 1.0
    A[:, 2:] = turn_matrix(omega, t - t_k).reshape(2 * k, 2)
    state = np.linalg.lstsq(A, p.ravel(), rcond=None)[0]
    p_k, v_k = state[:2], state[2:]

    def evaluate(tq: FloatArray) -> tuple[FloatArray, FloatArray]:
        tau = tq - t_k
        c, s = np.cos(omega * tau), np.sin(omega * tau)
        vel: FloatArray = np.stack([c * v_k[0] - s * v_k[1], s * v_k[0] + c * v_k[1]], -1)
        pos = np.asarray(p_k + turn_matrix(omega, tau) @ v_k, dtype=float)
        return pos, vel

    return Prediction(evaluate, float(t[0]) - horizon, math.inf, "arc", t_k, k)


def predict(times: npt.ArrayLike, positions: npt.ArrayLike, intent: IntentConfig) -> Prediction:
    """The prediction ``intent.method`` makes from one object's history.

    Parameters
    ----------
    times : array_like, shape (k,)
        Capture times, s.
    positions : array_like, shape (k, 2)
        Measured positions, m.
    intent : IntentConfig

    Returns
    -------
    Prediction
    """
    if intent.method == "kalman":
        return kalman_prediction(
            times,
            positions,
            process_noise=intent.process_noise,
            measurement_noise=intent.measurement_noise,
        )
    fn = PREDICTORS[intent.method]
    return fn(times, positions, degree=intent.degree, window=intent.window, horizon=intent.horizon)


#: method name -> predictor function
PREDICTORS: dict[str, Callable[..., Prediction]] = {
    "neville": neville_prediction,
    "least-squares": least_squares_prediction,
    "kalman": kalman_prediction,
    "arc": arc_prediction,
}
registry.register("controller.intent.method", PREDICTORS)
#: The predictors that stay physically plausible at any look-ahead (no polynomial to blow
#: up): ``controller.plausible_intent`` leaves them as they are.
BOUNDED = frozenset({"kalman", "arc"})
