"""How far to trust a prediction: its position uncertainty, and a plausibility guard.

* :func:`spread` -- the per-axis standard deviation ``sigma(t)`` (m) of a
  prediction's position error, from two sources:

  - measurement noise carried through the predictor: every predictor of
    :mod:`~pursuit_ocp.mission.intent` is linear in the measured positions,
    ``p_hat(t) = sum_j w_j(t) z_j``, so noise of std ``sigma_m`` on each sample
    gives ``sigma_m sqrt(sum_j w_j(t)^2)``; the weights are the predictor applied
    to unit samples (exact, whatever the predictor);
  - model error: the motion is not the predictor's polynomial. Its size is
    measured on the object's own history (the innovations: each new sample against
    the predictions made before it, at their look-aheads, less the part the noise
    explains: :func:`innovation_excess`, :func:`model_accel`) as an acceleration
    ``a`` (m/s^2), at least ``accel_floor``; it
    contributes ``a tau^2 / 2`` at look-ahead ``tau`` past the newest sample.
    With a single sample the velocity is unknown: ``speed_prior tau``.

  Beyond ``horizon`` past the newest sample ``sigma`` stays at its value there.
  The radius that holds the true position with probability ``1 - risk`` is
  :func:`chance_radius` (isotropic 2-D Gaussian: ``sigma sqrt(-2 ln risk)``).

* :func:`plausible` -- a prediction that stays physically plausible far out: the
  polynomial's degree is trusted only up to a short look-ahead (its noise
  amplification grows like ``tau^degree``); past it the prediction continues at the velocity of a
  least-squares line over the window (the lowest-variance estimate), capped at
  the largest speed measured between samples of the window, instead of the
  polynomial's own (noise-amplified) velocity there.

Units: s, m, m/s, m/s^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional, Sequence

import numpy as np
import numpy.typing as npt

from ..model.solution import FloatArray
from ..scenario.config import IntentConfig
from .intent import Prediction, guarded, predict

__all__ = ["Spread", "spread", "chance_radius", "innovation_excess", "model_accel", "plausible"]


@dataclass(frozen=True)
class Spread:
    """``sigma(t)``, the per-axis std of a prediction's position error (see the module).

    Attributes
    ----------
    grid : ndarray, shape (n,)
        Times it is tabulated at, s (from the newest sample to ``horizon`` past it).
    sigma : ndarray, shape (n,)
        Its value there, m; constant outside the grid.
    noise : ndarray, shape (n,)
        The part measurement noise explains, m.
    accel : float
        The model-error acceleration it uses, m/s^2 (nan with a single sample).
    """

    grid: FloatArray
    sigma: FloatArray
    noise: FloatArray
    accel: float

    def __call__(self, t: npt.ArrayLike) -> FloatArray:
        """``sigma`` at times ``t`` (n,), shape (n,), m."""
        return np.interp(np.atleast_1d(np.asarray(t, dtype=float)), self.grid, self.sigma)


def chance_radius(sigma: npt.ArrayLike, risk: float) -> FloatArray:
    """The radius (m) holding an isotropic 2-D Gaussian error of per-axis std ``sigma`` (m)
    with probability ``1 - risk`` (``0 < risk < 1``): ``sigma sqrt(-2 ln risk)``."""
    if not 0.0 < risk < 1.0:
        raise ValueError(f"risk must be in (0, 1), got {risk!r}")
    return np.asarray(sigma, dtype=float) * math.sqrt(-2.0 * math.log(risk))


def innovation_excess(error: npt.ArrayLike, noise: float, sigma_m: float) -> float:
    """One innovation's squared error beyond what noise explains, m^2 (may be negative).

    With model error ``a tau^2 / 2`` per axis at look-ahead ``tau``, its expectation is
    ``a^2 tau^4 / 2``; so ``a^2 = sum(excess) / sum(tau^4 / 2)`` over several
    innovations (a ratio estimator, unbiased in the sums) -- see :func:`model_accel`.

    Parameters
    ----------
    error : array_like, shape (2,)
        A new sample minus a prediction made before it, m.
    noise : float
        That prediction's noise std there (:attr:`Spread.noise`), m.
    sigma_m : float
        Std of the new sample, m.
    """
    e = np.asarray(error, dtype=float)
    return float(e @ e) - 2.0 * (sigma_m**2 + noise**2)


def model_accel(excess: Sequence[float], tau: Sequence[float]) -> float:
    """The model-error acceleration (m/s^2) of innovations ``excess`` (m^2, from
    :func:`innovation_excess`) at look-aheads ``tau`` (s): ``sqrt(max(sum(excess) /
    sum(tau^4 / 2), 0))``; 0 without innovations."""
    den = float(np.sum(np.asarray(tau, dtype=float) ** 4) / 2.0)
    return math.sqrt(max(float(np.sum(excess)) / den, 0.0)) if den > 0 else 0.0


def spread(
    times: npt.ArrayLike,
    intent: IntentConfig,
    *,
    sigma_m: float,
    accel: float,
    speed_prior: float,
    horizon: float,
    guard: Optional[float] = None,
    step: float = 0.05,
) -> Spread:
    """The position uncertainty of a prediction from samples at ``times`` (see the module).

    Parameters
    ----------
    times : array_like, shape (k,)
        Strictly increasing capture times of the samples, s.
    intent : IntentConfig
        The predictor (its weights carry the noise).
    sigma_m : float
        Std of one position measurement, m.
    accel : float
        Model-error acceleration, m/s^2 (e.g. from :func:`innovation_excess`).
    speed_prior : float
        Std of the unknown velocity with a single sample, m/s.
    horizon : float
        Look-ahead past the newest sample beyond which sigma stays constant, s.
    guard : float, optional
        The prediction is :func:`plausible` with this guard horizon (its weights then
        are those of the uncapped continuation), s.
    step : float
        Tabulation step, s.

    Returns
    -------
    Spread
    """
    t = np.asarray(times, dtype=float).ravel()
    tau = np.arange(0.0, horizon + step, step)
    grid = t[-1] + tau
    if t.size == 1:
        noise = np.full(tau.size, float(sigma_m))
        return Spread(grid, np.hypot(noise, speed_prior * tau), noise, math.nan)
    if intent.method == "arc":  # given its turn rate, linear in the samples: a line's weights
        intent = replace(intent, method="least-squares", degree=1)
    k = min(t.size, max(intent.window, 2) if intent.method != "kalman" else 8)
    # the predictor applied to the k newest unit samples at once (one column each)
    unit = np.zeros((t.size, k))
    unit[t.size - k :, :] = np.eye(k)
    weights = predict(t, unit, intent)
    if guard is not None:
        weights = plausible(weights, t[-k:], unit[-k:], guard, capped=False)
    noise = sigma_m * np.sqrt(np.sum(weights(grid) ** 2, axis=1))
    return Spread(grid, np.hypot(noise, 0.5 * accel * tau**2), noise, float(accel))


def plausible(
    prediction: Prediction,
    times: npt.ArrayLike,
    positions: npt.ArrayLike,
    horizon: float,
    *,
    capped: bool = True,
) -> Prediction:
    """``prediction`` continued past ``t_last + horizon`` at the least-squares line's
    velocity over the samples (capped at the largest measured inter-sample speed).

    Parameters
    ----------
    prediction : Prediction
        Made from ``times`` and ``positions``.
    times : array_like, shape (k,)
        The samples the prediction was made from, s.
    positions : array_like, shape (k, 2)
        m.
    horizon : float
        The guard horizon past the newest sample, s.
    capped : bool
        Cap the continuation's speed (False: the linear map of the samples, as the
        noise weights of :func:`spread` need; positions may then be ``(k, d)``).

    Returns
    -------
    Prediction
        The same prediction where ``k < 3`` (it is already a line or static).
    """
    t = np.asarray(times, dtype=float).ravel()
    p = np.asarray(positions, dtype=float).reshape(t.size, -1)
    if t.size < 3:
        return prediction
    slope = np.polynomial.polynomial.polyfit(t - t[-1], p, 1)[1]  # (d,), m/s
    if capped:
        cap = float(np.max(np.linalg.norm(np.diff(p, axis=0) / np.diff(t)[:, None], axis=1)))
        speed = float(np.linalg.norm(slope))
        if speed > cap > 0.0:
            slope = slope * (cap / speed)
    t_hi = float(t[-1]) + horizon
    inner = prediction

    def evaluate(tq: FloatArray) -> tuple[FloatArray, FloatArray]:
        # Past t_hi the inner prediction stands at its value there and the line takes over.
        pos, vel = guarded(inner.evaluate, np.minimum(tq, t_hi), inner.t_lo, inner.t_hi)
        past = tq - t_hi
        beyond = past > 0
        if beyond.any():
            pos += np.maximum(past, 0.0)[:, None] * slope
            vel[beyond] = slope
        return pos, vel

    return Prediction(evaluate, inner.t_lo, math.inf, inner.method, inner.t_last, inner.n_samples)
