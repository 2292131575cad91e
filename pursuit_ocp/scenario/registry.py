"""The names a scenario may choose, each list kept where its choices are implemented.

The loader validates ``solver.backend``, ``solver.method``, ``solver.turn_rate``
(its names; it also takes a number), ``controller.mode``, ``controller.intent.method``,
``controller.budget_clock`` and ``robot.kind`` against the lists registered here, and
the JSON Schema (:mod:`pursuit_ocp.scenario.schema`) publishes them, but neither
defines them: the layer that implements a choice registers its
names when it is imported (the back ends in :mod:`pursuit_ocp.solvers.backends`,
the predictors in :mod:`pursuit_ocp.mission.intent`, ...). So the loader, at the
bottom, never imports upward. Importing :mod:`pursuit_ocp` imports every layer,
so every list is complete before any scenario is read.
"""

from __future__ import annotations

from typing import Iterable

__all__ = ["register", "choices", "REGISTERED_KEYS"]

#: Every key path whose values are registered, in the order the schema lists them.
REGISTERED_KEYS = (
    "solver.method",
    "solver.backend",
    "solver.margin_constraints",
    "solver.turn_rate",
    "controller.mode",
    "controller.intent.method",
    "controller.budget_clock",
    "robot.kind",
)

_CHOICES: dict[str, tuple[str, ...]] = {}


def register(key_path: str, names: Iterable[str]) -> None:
    """Add the names one implementation accepts for a key (in order, once each).

    Parameters
    ----------
    key_path : str
        One of :data:`REGISTERED_KEYS`, e.g. ``'solver.backend'``.
    names : iterable of str
        The values this implementation handles, e.g. ``('newton',)``.

    Raises
    ------
    KeyError
        For a key path that is not in :data:`REGISTERED_KEYS` (a typo would
        otherwise register a list nobody reads).
    """
    if key_path not in REGISTERED_KEYS:
        raise KeyError(f"{key_path!r} is not a registered key (one of {REGISTERED_KEYS})")
    known = _CHOICES.get(key_path, ())
    _CHOICES[key_path] = known + tuple(n for n in dict.fromkeys(names) if n not in known)


def choices(key_path: str) -> tuple[str, ...]:
    """The names registered for a key so far, in registration order.

    Raises
    ------
    LookupError
        When nothing is registered for ``key_path`` (its implementing layer
        was never imported: import :mod:`pursuit_ocp` first).
    """
    names = _CHOICES.get(key_path)
    if not names:
        raise LookupError(f"no values registered for {key_path!r}; import pursuit_ocp first")
    return names
