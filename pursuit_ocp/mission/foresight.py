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

from typing import Optional, Sequence

import numpy as np

from ..scenario.config import Scenario
from .history import TARGET, MeasurementHistory
from .intent import Prediction, predict
from .uncertainty import Spread, innovation_excess, model_accel, plausible, spread

__all__ = ["Foresight", "INNOVATIONS", "PAST_PREDICTIONS"]

#: How many of an object's newest innovations its model-error acceleration is taken from.
INNOVATIONS = 16
#: How many earlier predictions of an object each new sample is compared with.
PAST_PREDICTIONS = 4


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
        self._innovations: dict[tuple[str, str], list[tuple[float, float]]] = {}
        self._earlier: dict[tuple[str, str], list[tuple[Prediction, Spread]]] = {}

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
        ctl, intent = self.ctl, self.ctl.intent
        times, positions = self.history.series(*key)
        earlier = self._earlier.setdefault(key, [])
        found = self._innovations.setdefault(key, [])
        for t, z in zip(times[self._count.get(key, 0) :], positions[self._count.get(key, 0) :]):
            for before, old in earlier:  # each new sample against the earlier predictions
                noise = float(np.interp(t, old.grid, old.noise))
                error = z - np.asarray(before(np.array([t])))[0]
                found.append((innovation_excess(error, noise, self.sigma_m), t - before.t_last))
        del found[:-INNOVATIONS]
        pred = predict(times, positions, intent)
        guard = (  # the degree is trusted one sample period ahead, then a line
            min(intent.horizon, ctl.sample_period)
            if ctl.plausible_intent and intent.method != "kalman"
            else None
        )
        if guard is not None:
            pred = plausible(pred, times, positions, guard)
        accel = model_accel([e for e, _ in found], [tau for _, tau in found])
        self._prediction[key] = pred
        self._spread[key] = spread(
            times,
            intent,
            sigma_m=self.sigma_m,
            accel=max(accel, ctl.accel_floor),
            speed_prior=ctl.speed_prior,
            horizon=ctl.uncertainty_horizon,
            guard=guard,
        )
        if pred.n_samples >= 2:  # a velocity is known: its errors measure the model's
            earlier.append((pred, self._spread[key]))
            del earlier[:-PAST_PREDICTIONS]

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
