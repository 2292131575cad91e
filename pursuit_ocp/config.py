"""Frozen configuration records of a scenario.

These are plain data. They are built and validated by :mod:`pursuit_ocp.loader`
(from a YAML file or a dict), so code that receives a :class:`Scenario` can
trust every field; no defaults are mutable and nothing here reads files.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from .motion import MotionLaw

__all__ = [
    "Mission", "Pursuer", "Weights", "Target", "Obstacle", "SolverConfig",
    "IntentConfig", "ControllerConfig", "RobotConfig", "Scenario",
]


@dataclass(frozen=True)
class Mission:
    """Interception time ``t_int`` (s) and the ball ``intercept_radius`` (m)."""

    t_int: float
    intercept_radius: float = 0.4


@dataclass(frozen=True)
class Pursuer:
    """Start position (m), initial heading (rad), velocity barrier (m/s), radius (m)."""

    start: tuple[float, float]
    v_max: float
    heading: float = 0.0
    radius: float = 0.2


@dataclass(frozen=True)
class Weights:
    """Weights of eq. (5): tracking ``w_d``, velocity barrier ``w_v``, default steering ``w_b``."""

    w_d: float
    w_v: float
    w_b: float


@dataclass(frozen=True)
class Target:
    """The target's ground-truth motion law and hull radius (m)."""

    motion: MotionLaw
    radius: float = 0.1


@dataclass(frozen=True)
class Obstacle:
    """An obstacle: unique ``name``, safety ``margin`` d_i (m, between centres),
    steering weight ``w_b`` (already resolved from the default), hull radius (m)."""

    name: str
    margin: float
    w_b: float
    motion: MotionLaw
    radius: float = 0.1


@dataclass(frozen=True)
class SolverConfig:
    """Direct-transcription settings.

    Attributes
    ----------
    nodes : int
        N, the number of intervals.
    method : {'direct', 'indirect', 'both'}
    max_starts : int
        Upper bound on the initial guesses the multi-start search tries.
    safety_epsilon : float
        ε of the explicit constraints ``|p - p_obs|^2 - d^2 >= ε`` (m^2).
    tolerance : float
        IPOPT's convergence tolerance.
    """

    nodes: int = 50
    method: str = "direct"
    max_starts: int = 24
    safety_epsilon: float = 1e-4
    tolerance: float = 1e-8


@dataclass(frozen=True)
class IntentConfig:
    """How target and obstacle motion is predicted from measurements."""

    method: str = "neville"
    degree: int = 2
    window: int = 4


@dataclass(frozen=True)
class ControllerConfig:
    """Open-loop or shrinking-horizon control (contract section 1.2)."""

    mode: str = "open-loop"
    replan_period: float = 0.8
    sample_period: float = 0.4
    intent: IntentConfig = field(default_factory=IntentConfig)


@dataclass(frozen=True)
class RobotConfig:
    """Which robot executes the plan in closed loop, and the seed of its random draws."""

    kind: str = "unicycle"
    seed: int = 0


@dataclass(frozen=True)
class Scenario:
    """A whole validated scenario. ``source`` is the file it came from, if any."""

    name: str
    mission: Mission
    pursuer: Pursuer
    weights: Weights
    target: Target
    obstacles: tuple[Obstacle, ...] = ()
    solver: SolverConfig = field(default_factory=SolverConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    description: str = ""
    source: Optional[Path] = None

    @property
    def closed_loop(self) -> bool:
        """True when the controller replans from measurements."""
        return self.controller.mode != "open-loop"
