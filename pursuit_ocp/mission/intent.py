"""Intent: predicted trajectories of target and obstacles from measured histories.

A predictor turns one object's measurement history -- capture times ``(k,)``
(s) and positions ``(k, 2)`` (m; any ``(k, d)`` works the same, column by
column) -- into a :class:`Prediction`, a callable
``t (n,) -> (n, 2)`` that the planner reads exactly like a motion law
(:data:`pursuit_ocp.model.problem.TrajectoryFn`). Three predictors:

* :func:`neville_prediction` -- the paper's choice (Sec. 3.2, App. B): the
  interpolating polynomial through ``degree + 1`` samples spread over the
  last ``window`` samples (Neville--Aitken's :func:`neville`; fitted once, evaluated by
  Horner's rule: a prediction is evaluated thousands of times a mission).
* :func:`least_squares_prediction` -- a least-squares polynomial of
  ``degree`` fitted to the last ``window`` samples (smooths noise).
* :func:`kalman_prediction` -- a constant-velocity Kalman filter over the
  whole history, extrapolated at its final velocity.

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
from typing import Callable, Literal, Union, overload

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray
from ..scenario import registry
from ..scenario.config import IntentConfig

__all__ = [
    "Prediction",
    "neville",
    "neville_prediction",
    "least_squares_prediction",
    "kalman_prediction",
    "predict",
    "PREDICTORS",
]

#: ``t (n,) -> (positions (n, 2), velocities (n, 2))``: what a predictor evaluates.
_Evaluate = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


@overload
def neville(
    t_nodes: npt.ArrayLike,
    y_nodes: npt.ArrayLike,
    t: npt.ArrayLike,
    *,
    derivative: Literal[False] = ...,
) -> FloatArray: ...
@overload
def neville(
    t_nodes: npt.ArrayLike, y_nodes: npt.ArrayLike, t: npt.ArrayLike, *, derivative: Literal[True]
) -> tuple[FloatArray, FloatArray]: ...
@overload
def neville(
    t_nodes: npt.ArrayLike, y_nodes: npt.ArrayLike, t: npt.ArrayLike, *, derivative: bool
) -> Union[FloatArray, tuple[FloatArray, FloatArray]]: ...
def neville(
    t_nodes: npt.ArrayLike, y_nodes: npt.ArrayLike, t: npt.ArrayLike, *, derivative: bool = False
) -> Union[FloatArray, tuple[FloatArray, FloatArray]]:
    """Evaluate the interpolating polynomial through the nodes by Neville's scheme.

    ``P[i, i+j](t) = ((t - t_{i+j}) P[i, i+j-1](t) + (t_i - t) P[i+1, i+j](t))
    / (t_i - t_{i+j})``, vectorised over the query times; with ``derivative``
    the same recursion differentiated gives ``dP/dt``.

    Parameters
    ----------
    t_nodes : array_like, shape (k,)
        Distinct node times, s.
    y_nodes : array_like, shape (k, d)
        Node values (e.g. d = 2 positions, m).
    t : array_like, shape (n,)
        Query times, s.
    derivative : bool
        Also return the time derivative.

    Returns
    -------
    values : ndarray, shape (n, d)
    rates : ndarray, shape (n, d)
        Only with ``derivative``; units of ``y`` per second.
    """
    tn = np.asarray(t_nodes, dtype=float)
    y = np.asarray(y_nodes, dtype=float)
    tq = np.asarray(t, dtype=float)[None, :, None]  # (1, n, 1)
    P = np.broadcast_to(y[:, None, :], (tn.size, tq.shape[1], y.shape[1])).copy()
    D = np.zeros_like(P)
    for j in range(1, tn.size):
        lo, hi = tn[:-j, None, None], tn[j:, None, None]  # t_i, t_{i+j}
        a, b = tq - hi, lo - tq
        if derivative:
            D = (P[:-1] - P[1:] + a * D[:-1] + b * D[1:]) / (lo - hi)
        P = (a * P[:-1] + b * P[1:]) / (lo - hi)
    return (P[0], D[0]) if derivative else P[0]


def clamp(t: FloatArray, lo: float, hi: float) -> FloatArray:
    """``t`` clipped to ``[lo, hi]``: ``np.clip``'s values, without its dispatch (a
    prediction is evaluated thousands of times a mission, on arrays of 1-400 times)."""
    return np.minimum(np.maximum(t, lo), hi)


def horner(s: FloatArray, coef: FloatArray) -> FloatArray:
    """The polynomials with coefficients ``coef`` (k, d), lowest degree first, at ``s``
    (n,): shape (n, d). ``numpy.polynomial.polynomial.polyval(s, coef).T`` computed in
    the same order (the same values, bit for bit), without its argument handling."""
    c = coef[:, :, None]  # (k, d, 1)
    out: FloatArray = c[-1] + s * 0.0
    for i in range(2, c.shape[0] + 1):
        out = c[-i] + out * s
    transposed: FloatArray = out.T
    return transposed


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
}
registry.register("controller.intent.method", PREDICTORS)
