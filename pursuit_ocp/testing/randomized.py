"""Random scenarios, random closed-loop missions and an exhaustive multi-start.

Generators for tests and benchmarks. Each draws only from the
:class:`numpy.random.Generator` it is given, so a seed always gives the same
scenario. Scenarios are built as dicts and go through the public loader
(:func:`~pursuit_ocp.scenario.loader.scenario_from_dict`), as a user's would.

* :func:`random_scenario` -- an open-loop scenario: 1-3 static or moving
  obstacles near the straight route, ``T_int`` 4-10 s, random weights.
* :func:`random_mission` -- a closed-loop scenario: turning targets (an arc,
  or straight then an arc); obstacles that are static, move straight,
  accelerate, stop (a moving segment then a static one) or start (static,
  then moving), timed to come near the straight route. The controller and
  robot use their defaults (default sensor noise) except for the seed.
* :func:`exhaustive_guesses` -- many random initial guesses, to check that a
  planner's multi-start finds the best local optimum.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.problem import ProblemData
from ..planning.initial import Guess, guess_from_path
from ..scenario.config import Scenario
from ..scenario.loader import scenario_from_dict

__all__ = ["random_scenario", "random_mission", "exhaustive_guesses"]


# ---------------------------------------------------------------------------
# open loop


def random_scenario(
    rng: np.random.Generator, n_obstacles: int | None = None, name: str = "random"
) -> Scenario:
    """An open-loop scenario: 1-3 obstacles near the straight route, ``T_int`` 4-10 s.

    The target moves straight; each obstacle is static (probability 0.4) or
    moves straight, and passes near the straight route from the pursuer's
    start to the target's position at ``T_int``. Start and target-at-``T_int``
    lie more than ``margin + 0.2`` m from every obstacle, so the scenario is
    feasible by construction. Weights ``w_d`` in [0, 1], ``w_v`` in [0.5, 1.5],
    per-obstacle ``w_b`` in [0.2, 1.5]; ``v_max`` in [1.2, 2] m/s.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness.
    n_obstacles : int, optional
        Number of obstacles (default: drawn from 1-3).
    name : str
        The scenario's name.

    Returns
    -------
    Scenario
    """
    m = int(rng.integers(1, 4)) if n_obstacles is None else n_obstacles
    T = float(rng.uniform(4, 10))
    v_max = float(rng.uniform(1.2, 2.0))
    start = rng.uniform(-1, 1, 2)
    heading = rng.uniform(0, 2 * np.pi)
    dist = rng.uniform(0.3, 0.6) * v_max * T
    tar_v = rng.uniform(-0.3, 0.3, 2)
    tar_end = start + dist * np.array([np.cos(heading), np.sin(heading)])
    obstacles: list[dict[str, Any]] = []
    while len(obstacles) < m:
        s = rng.uniform(0.25, 0.75)
        margin = float(rng.uniform(0.3, 0.7))
        near = start + s * (tar_end - start) + rng.normal(0, 0.4, 2)
        if rng.random() < 0.4:
            motion = {"type": "static", "position": near.tolist()}
            p0 = pT = near
        else:
            vel = rng.uniform(-0.8, 0.8, 2)
            p0 = near - vel * s * T
            pT = p0 + vel * T
            motion = {"type": "linear", "start": p0.tolist(), "velocity": vel.tolist()}
        # Feasible by construction: start and target-at-T well outside the margin.
        if np.hypot(*(p0 - start)) > margin + 0.2 and np.hypot(*(pT - tar_end)) > margin + 0.2:
            obstacles.append(
                {
                    "name": f"obs{len(obstacles)}",
                    "margin": margin,
                    "w_b": float(rng.uniform(0.2, 1.5)),
                    "motion": motion,
                }
            )
    return scenario_from_dict(
        {
            "name": name,
            "mission": {"t_int": T},
            "pursuer": {"start": start.tolist(), "v_max": v_max},
            "weights": {
                "w_d": float(rng.uniform(0.0, 1.0)),
                "w_v": float(rng.uniform(0.5, 1.5)),
                "w_b": 0.8,
            },
            "target": {
                "motion": {
                    "type": "linear",
                    "start": (tar_end - tar_v * T).tolist(),
                    "velocity": tar_v.tolist(),
                }
            },
            "obstacles": obstacles,
        }
    )


def exhaustive_guesses(
    data: ProblemData, nodes: int, n: int, rng: np.random.Generator
) -> list[Guess]:
    """``n`` random initial guesses: paths through 1-2 random via-points, random timing.

    Each path runs from the pursuer's start through its via-points (spread
    about the straight route with a standard deviation of half its length,
    at least 0.5 m) to the target's position at ``t_final``, and is timed by
    a random power-law warp of the nodes.

    Parameters
    ----------
    data : ProblemData
        The problem instance (start, horizon, target).
    nodes : int
        Number of intervals ``N`` of the transcription; each guess has
        ``N + 1`` nodes.
    n : int
        Number of guesses.
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    list of Guess
        Labelled ``exhaustive0``, ``exhaustive1``, ...
    """
    tau = np.linspace(0, 1, nodes + 1)
    h = (data.t_final - data.t0) / nodes
    p_end = data.target_end()
    scale = max(1.0, np.hypot(*(p_end - data.start)))
    out = []
    for k in range(n):
        n_via = int(rng.integers(1, 3))
        s_via = np.sort(rng.uniform(0.1, 0.9, n_via))
        pts = (
            [data.start]
            + [data.start + s * (p_end - data.start) + rng.normal(0, 0.5 * scale, 2) for s in s_via]
            + [p_end]
        )
        knots = np.concatenate([[0], s_via, [1]])
        warp = np.clip(tau ** rng.uniform(0.4, 2.5), 0, 1)
        X = np.vstack([np.interp(warp, knots, [p[j] for p in pts]) for j in range(2)])
        out.append(guess_from_path(X, h, f"exhaustive{k}"))
    return out


# ---------------------------------------------------------------------------
# closed loop


def _target(rng: np.random.Generator, T: float) -> dict:
    """A turning target's motion law (dict): an arc, or straight then an arc."""
    speed = float(rng.uniform(0.1, 0.35))
    heading = float(rng.uniform(0, 360))
    turn = float(rng.choice([-1, 1]) * rng.uniform(5, 20))
    start = rng.uniform(-1, 1, 2).tolist()
    if rng.random() < 0.5:
        return {
            "type": "arc",
            "start": start,
            "speed": speed,
            "heading_deg": heading,
            "turn_rate_deg": turn,
        }
    t1 = float(rng.uniform(0.2, 0.6) * T)
    return {
        "type": "phases",
        "start": start,
        "segments": [
            {"duration": t1, "motion": {"type": "linear", "speed": speed, "heading_deg": heading}},
            {
                "duration": T,
                "motion": {
                    "type": "arc",
                    "speed": speed,
                    "heading_deg": heading,
                    "turn_rate_deg": turn,
                },
            },
        ],
    }


def _obstacle(rng: np.random.Generator, near: np.ndarray, t_near: float, T: float):
    """A motion law passing (about) ``near`` at time ``t_near``; returns (law, kind)."""
    kind = rng.choice(["static", "linear", "accelerating", "stopping", "starting"])
    speed = float(rng.uniform(0.1, 0.6))
    heading = float(rng.uniform(0, 2 * np.pi))
    u = np.array([np.cos(heading), np.sin(heading)])
    deg = float(np.degrees(heading))
    if kind == "static":
        return {"type": "static", "position": near.tolist()}, kind
    if kind == "linear":
        return {
            "type": "linear",
            "start": (near - speed * t_near * u).tolist(),
            "speed": speed,
            "heading_deg": deg,
        }, kind
    if kind == "accelerating":
        acc = float(rng.uniform(0.02, 0.08))
        s = speed * t_near + 0.5 * acc * t_near**2
        return {
            "type": "linear",
            "start": (near - s * u).tolist(),
            "speed": speed,
            "heading_deg": deg,
            "acceleration": acc,
        }, kind
    move = float(rng.uniform(0.3, 0.8) * T)
    if kind == "stopping":  # moves, then stops on the route
        return {
            "type": "phases",
            "start": (near - speed * min(move, t_near) * u).tolist(),
            "segments": [
                {
                    "duration": min(move, t_near),
                    "motion": {"type": "linear", "speed": speed, "heading_deg": deg},
                },
                {"duration": T, "motion": {"type": "static"}},
            ],
        }, kind
    wait = float(rng.uniform(0.1, 0.5) * t_near)  # waits, then moves across the route
    return {
        "type": "phases",
        "start": (near - speed * (t_near - wait) * u).tolist(),
        "segments": [
            {"duration": wait, "motion": {"type": "static"}},
            {"duration": T, "motion": {"type": "linear", "speed": speed, "heading_deg": deg}},
        ],
    }, kind


def random_mission(
    rng: np.random.Generator, name: str = "random-mission", nodes: int = 40, max_starts: int = 8
) -> Scenario:
    """A closed-loop scenario (``controller.mode: shrinking``): 1-3 obstacles, ``T_int`` 5-9 s.

    The pursuer starts 1 m to ``0.45 v_max T_int`` from the target's start,
    ``v_max`` in [1, 1.8] m/s. Each obstacle is kept only when it starts more
    than ``margin + 0.4`` m from the pursuer and stays that far from the
    target over the last 30 % of the mission; draws that give no obstacle, or
    a scenario the loader rejects, are redrawn.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness (it also draws ``robot.seed``).
    name : str
        The scenario's name.
    nodes : int
        ``solver.nodes``.
    max_starts : int
        ``solver.max_starts``.

    Returns
    -------
    Scenario
    """
    T = float(rng.uniform(5, 9))
    v_max = float(rng.uniform(1.0, 1.8))
    while True:
        target = _target(rng, T)
        start = np.asarray(target["start"]) + rng.uniform(1.0, 0.45 * v_max * T) * np.array(
            [np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a)]
        )
        base = {
            "name": name,
            "mission": {"t_int": T},
            "pursuer": {
                "start": start.tolist(),
                "v_max": v_max,
                "heading_deg": float(rng.uniform(0, 360)),
            },
            "weights": {"w_d": float(rng.uniform(0.2, 1.0)), "w_v": 1.0, "w_b": 0.8},
            "target": {"motion": target},
            "obstacles": [],
            "solver": {"nodes": nodes, "max_starts": max_starts},
            "controller": {"mode": "shrinking"},
            "robot": {"seed": int(rng.integers(0, 2**31))},
        }
        _add_obstacles(rng, base, start, T)
        if base["obstacles"]:
            try:
                return scenario_from_dict(base)
            except Exception:
                continue


def _add_obstacles(rng: np.random.Generator, base: dict, start: np.ndarray, T: float) -> None:
    """Append 1-3 drawn obstacles to ``base['obstacles']`` (at most 50 draws)."""
    law = scenario_from_dict({**base, "controller": {}}).target.motion
    tt = np.linspace(0, T, 200)
    p_tar = law.position(tt)
    end = p_tar[-1]
    m = int(rng.integers(1, 4))
    tries = 0
    while len(base["obstacles"]) < m and tries < 50:
        tries += 1
        s = float(rng.uniform(0.2, 0.75))
        margin = float(rng.uniform(0.2, 0.5))
        near = start + s * (end - start) + rng.normal(0, 0.3, 2)
        motion, _ = _obstacle(rng, near, s * T, T)
        trial = {
            **base,
            "controller": {},
            "obstacles": [{"name": "probe", "margin": margin, "motion": motion}],
        }
        try:
            pos = scenario_from_dict(trial).obstacles[0].motion.position(tt)
        except Exception:
            continue
        # Clear of the start, and of the target over the last 30 % of the mission.
        if np.hypot(*(pos[0] - start)) < margin + 0.4:
            continue
        if np.min(np.hypot(*(pos[140:] - p_tar[140:]).T)) < margin + 0.4:
            continue
        base["obstacles"].append(
            {
                "name": f"obs{len(base['obstacles'])}",
                "margin": margin,
                "w_b": float(rng.uniform(0.5, 1.5)),
                "motion": motion,
            }
        )
