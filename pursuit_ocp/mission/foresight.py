"""Every object's prediction and its uncertainty, kept up to date as measurements arrive.

:class:`Foresight` watches a :class:`~pursuit_ocp.mission.history.MeasurementHistory`.
When an object has new samples it remakes that object's prediction
(:func:`~pursuit_ocp.mission.intent.predict`, with ``controller.plausible_intent``
the :func:`~pursuit_ocp.mission.uncertainty.plausible` continuation) and its
:class:`~pursuit_ocp.mission.uncertainty.Spread`, whose model-error
acceleration comes from the object's last :data:`INNOVATIONS` innovations (each
new sample against the last :data:`PAST_PREDICTIONS` predictions made before it,
at their look-aheads: the errors the predictor actually makes, beyond noise). This is the estimator:
it runs at the measurement rate, so a replan and the safety layer only read it.

Units: s, m, m/s^2.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional, Sequence

import numpy as np

from ..model.solution import FloatArray
from ..scenario.config import ControllerConfig, IntentConfig, Scenario
from .history import TARGET, MeasurementHistory
from .intent import BOUNDED, Prediction, predict
from .uncertainty import Spread, innovation_excess, model_accel, plausible, spread

__all__ = [
    "Foresight",
    "candidates",
    "INNOVATIONS",
    "PAST_PREDICTIONS",
    "MIN_INNOVATIONS",
    "CALIBRATION",
]

#: How many of an object's newest innovations its model-error acceleration is taken from.
INNOVATIONS = 16
#: How many earlier predictions of an object each new sample is compared with.
PAST_PREDICTIONS = 4
#: How many of an object's newest innovations calibrate its spread (``calibrate_spread``).
CALIBRATION = 40
#: Innovations every predictor needs before :func:`candidates` are compared.
MIN_INNOVATIONS = 4


def candidates(ctl: ControllerConfig) -> tuple[IntentConfig, ...]:
    """The predictors compared on each object's own history (``controller.intent_selection``):
    the configured one first; then a least-squares line over its window (the
    lowest-variance predictor: best when noise dominates), a least-squares parabola
    over twice the window (best for smooth manoeuvres seen through little noise) and a
    coordinated turn over twice the window (an object that steers: the parabola's
    curvature without its blow-up, bounded at any look-ahead)."""
    intent = ctl.intent
    if not ctl.intent_selection:
        return (intent,)
    line = replace(intent, method="least-squares", degree=1, window=max(intent.window, 2))
    parabola = replace(intent, method="least-squares", degree=2, window=2 * max(intent.window, 3))
    arc = replace(intent, method="arc", degree=1, window=2 * max(intent.window, 3))
    return (intent, line, parabola, arc)


class Foresight:
    """Predictions and their spreads of the target and every obstacle of a mission.

    Parameters
    ----------
    scenario : Scenario
        ``controller.intent`` and the uncertainty settings of ``controller``;
        ``robot.camera_std`` is the measurement noise.
    history : MeasurementHistory
        The mission's measurements (:meth:`update` reads the new ones).
    """

    def __init__(self, scenario: Scenario, history: MeasurementHistory):
        self.ctl, self.history = scenario.controller, history
        self.sigma_m = float(scenario.robot.camera_std)
        self._count: dict[tuple[str, str], int] = {}
        self._prediction: dict[tuple[str, str], Prediction] = {}
        self._spread: dict[tuple[str, str], Spread] = {}
        self._innovations: dict[tuple[str, str], list[list[tuple[float, float, float]]]] = {}
        self._earlier: dict[tuple[str, str], list[list[tuple[Prediction, Spread]]]] = {}
        self._ratios: dict[tuple[str, str], list[list[float]]] = {}
        self._candidates = candidates(scenario.controller)

    def update(self) -> bool:
        """Remake what new samples changed; True if anything did."""
        changed = False
        for key in self.history.keys():
            n = self.history.count(*key)
            if n and n != self._count.get(key, 0):
                self._refresh(key)
                self._count[key] = n
                changed = True
        return changed

    def _refresh(self, key: tuple[str, str]) -> None:
        times, positions = self.history.series(*key)
        seen = self._count.get(key, 0)
        options = self._candidates
        earlier = self._earlier.setdefault(key, [[] for _ in options])
        found = self._innovations.setdefault(key, [[] for _ in options])
        ratios = self._ratios.setdefault(key, [[] for _ in options])
        for i in range(len(options)):  # each new sample against each option's predictions
            for t, z in zip(times[seen:], positions[seen:]):
                for before, old in earlier[i]:
                    noise = float(np.interp(t, old.grid, old.noise))
                    error = z - np.asarray(before(np.array([t])))[0]
                    excess = innovation_excess(error, noise, self.sigma_m)
                    found[i].append((excess, t - before.t_last, float(error @ error)))
                    ratios[i].append(self._unexplained(error, old, t, t - before.t_last))
            del found[i][:-INNOVATIONS]
            del ratios[i][:-CALIBRATION]
        made = [
            self._option(intent, times, positions, found[i]) for i, intent in enumerate(options)
        ]
        best = self._choose(found)
        pred, base = made[best]
        drift = self._calibration(ratios[best])
        self._prediction[key] = pred
        if drift > 0.0:  # a velocity error the base model does not explain, grown linearly
            tau = base.grid - base.grid[0]
            base = replace(base, sigma=np.hypot(base.sigma, drift * tau))
        self._spread[key] = base
        if len(times) >= 2:  # a velocity is known: its errors measure the model's
            for i, (pred, sp) in enumerate(made):
                earlier[i].append((pred, sp))
                del earlier[i][:-PAST_PREDICTIONS]

    def _option(
        self,
        intent: IntentConfig,
        times: FloatArray,
        positions: FloatArray,
        found: list[tuple[float, float, float]],
    ) -> tuple[Prediction, Spread]:
        """One predictor's prediction of a history and its spread."""
        ctl = self.ctl
        pred = predict(times, positions, intent)
        guard = (  # the degree is trusted one sample period ahead, then a line
            min(intent.horizon, ctl.sample_period)
            if ctl.plausible_intent and intent.method not in BOUNDED and intent.degree > 1
            else None
        )
        if guard is not None:
            w = max(intent.window, 2)  # the line over the predictor's own window
            pred = plausible(pred, times[-w:], positions[-w:], guard)
        accel = model_accel([e for e, _, _ in found], [tau for _, tau, _ in found])
        sp = spread(
            times,
            intent,
            sigma_m=self.sigma_m,
            accel=max(accel, ctl.accel_floor),
            speed_prior=ctl.speed_prior,
            horizon=ctl.uncertainty_horizon,
            guard=guard,
        )
        return pred, sp

    def _unexplained(self, error: FloatArray, old: Spread, t: float, tau: float) -> float:
        """The velocity error (m/s, per axis) one innovation needs beyond ``old``'s spread
        for its chance radius to hold it: ``sqrt(max(|e|^2 / c^2 - sigma^2, 0)) / tau``
        with ``c`` the chance radius per sigma (0 without ``controller.risk``)."""
        if self.ctl.risk is None or tau <= 0.0:
            return 0.0
        c2 = -2.0 * math.log(self.ctl.risk)
        sigma = float(old(np.array([t]))[0])
        return math.sqrt(max(float(error @ error) / c2 - sigma**2, 0.0)) / tau

    def _calibration(self, needed: list[float]) -> float:
        """The velocity-error std (m/s) to add, growing linearly with the look-ahead, so
        that the chance radius holds the object's own recent innovations at the chance
        level (split-conformal: the finite-sample ``(1 - risk)`` quantile of what each
        innovation needed, :meth:`_unexplained`); 0 until 2 x :data:`MIN_INNOVATIONS`
        are in, or with ``calibrate_spread`` off."""
        risk = self.ctl.risk
        if not self.ctl.calibrate_spread or risk is None or len(needed) < 2 * MIN_INNOVATIONS:
            return 0.0
        n = len(needed)
        level = min(np.ceil((n + 1) * (1.0 - risk)) / n, 1.0)
        return float(np.quantile(needed, level, method="higher"))

    def _choose(self, found: list[list[tuple[float, float, float]]]) -> int:
        """The option whose recent innovations are smallest (mean squared error over the
        same samples and look-aheads, so the comparison is fair); the configured one
        until every option has :data:`MIN_INNOVATIONS`."""
        counts = [len(f) for f in found]
        if len(found) == 1 or min(counts) < MIN_INNOVATIONS:
            return 0
        n = min(counts)
        scores = [float(np.mean([sq for _, _, sq in f[-n:]])) for f in found]
        return int(np.argmin(scores))

    def predictions(
        self, only: Optional[Sequence[str]] = None
    ) -> tuple[Prediction, tuple[Prediction, ...]]:
        """The target's prediction and the obstacles' (scenario order; with ``only``, just
        those, each measured at least once), as
        :meth:`~pursuit_ocp.mission.history.MeasurementHistory.predictions` makes them."""
        self.update()
        names = self._names(only)
        return self._prediction[TARGET], tuple(self._prediction[("obstacle", n)] for n in names)

    def spreads(self, only: Optional[Sequence[str]] = None) -> tuple[Spread, ...]:
        """The obstacles' spreads, in the order of :meth:`predictions`."""
        self.update()
        return tuple(self._spread[("obstacle", n)] for n in self._names(only))

    def _names(self, only: Optional[Sequence[str]]) -> list[str]:
        keys = [k for k in self.history.keys() if k[0] == "obstacle"]
        return [k[1] for k in keys if only is None or k[1] in only]
