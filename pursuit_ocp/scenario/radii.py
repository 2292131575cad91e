"""Warnings about a valid scenario: margins that do not respect the bodies' radii.

The margin d_i is between the pursuer's centre and the obstacle's
(representative circle's) centre. The two bodies cannot touch while it holds
only when ``d_i >= r_obs + r_pursuer``; a smaller margin is legal but is
reported (:func:`scenario_warnings`): one line in the ``pursuit-solve``
summary, one entry of the result JSON's ``warnings`` list, and bad input
(exit 2) under ``pursuit-solve --strict``
(:func:`strict_check`).

The paper asks only the weaker ``d_i^2 > r_obs^2 + r_pursuer^2`` (Sec. 2); each
message says whether that one holds. Units: m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ScenarioError
from .config import Scenario

__all__ = ["ScenarioWarning", "scenario_warnings", "strict_check", "WARNING_KINDS"]

#: The kinds of :class:`ScenarioWarning`.
WARNING_KINDS = ("radii",)


@dataclass(frozen=True)
class ScenarioWarning:
    """One warning: its ``kind`` (:data:`WARNING_KINDS`), the scenario ``key`` it is about
    and a one-line ``message``."""

    kind: str
    key: str
    message: str

    def to_dict(self) -> dict[str, Any]:
        """``{kind, key, message}``, the entry of the result JSON's ``warnings``."""
        return {"kind": self.kind, "key": self.key, "message": self.message}


def scenario_warnings(scenario: Scenario) -> tuple[ScenarioWarning, ...]:
    """The warnings of a scenario, in key order.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    tuple of ScenarioWarning
        One ``radii`` warning per obstacle whose margin is below
        ``radius + pursuer.radius``.
    """
    r_p = scenario.pursuer.radius
    out = []
    for i, obs in enumerate(scenario.obstacles):
        need = obs.radius + r_p
        if obs.margin < need - 1e-9:  # 0.1 + 0.2 is not 0.3 in floats
            weak = obs.margin**2 > obs.radius**2 + r_p**2
            out.append(
                ScenarioWarning(
                    "radii",
                    f"obstacles[{i}].margin",
                    f"margin {obs.margin:g} m < r_obs {obs.radius:g} m + r_pursuer {r_p:g} m = "
                    f"{need:g} m: the bodies of {obs.name!r} and the pursuer can touch while the "
                    f"margin holds (the paper's d^2 > r_obs^2 + r_pur^2 "
                    f"{'holds' if weak else 'fails too'})",
                )
            )
    return tuple(out)


def strict_check(scenario: Scenario) -> None:
    """Raise the first warning as bad input (``pursuit-solve --strict``).

    Raises
    ------
    ScenarioError
        Naming the scenario's file and the warning's key.
    """
    for warning in scenario_warnings(scenario):
        raise ScenarioError(
            scenario.source, warning.key, warning.message + " (--strict makes this an error)"
        )
