"""Random scenarios and an exhaustive multi-start, shared by tests and benchmarks.

Scenarios are built as dicts and go through the public loader, as a user's would.
"""
from __future__ import annotations

import numpy as np

from pursuit_ocp import Scenario, scenario_from_dict
from pursuit_ocp.planning.initial import guess_from_path
from pursuit_ocp.model.problem import ProblemData


def random_scenario(rng: np.random.Generator, n_obstacles: int | None = None,
                    name: str = "random") -> Scenario:
    """1-3 static or moving obstacles near the straight route, T_int 4-10 s, random weights."""
    m = int(rng.integers(1, 4)) if n_obstacles is None else n_obstacles
    T = float(rng.uniform(4, 10))
    v_max = float(rng.uniform(1.2, 2.0))
    start = rng.uniform(-1, 1, 2)
    heading = rng.uniform(0, 2 * np.pi)
    dist = rng.uniform(0.3, 0.6) * v_max * T
    tar_v = rng.uniform(-0.3, 0.3, 2)
    tar_end = start + dist * np.array([np.cos(heading), np.sin(heading)])
    obstacles = []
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
            obstacles.append({"name": f"obs{len(obstacles)}", "margin": margin,
                              "w_b": float(rng.uniform(0.2, 1.5)), "motion": motion})
    return scenario_from_dict({
        "name": name,
        "mission": {"t_int": T},
        "pursuer": {"start": start.tolist(), "v_max": v_max},
        "weights": {"w_d": float(rng.uniform(0.0, 1.0)), "w_v": float(rng.uniform(0.5, 1.5)),
                    "w_b": 0.8},
        "target": {"motion": {"type": "linear", "start": (tar_end - tar_v * T).tolist(),
                              "velocity": tar_v.tolist()}},
        "obstacles": obstacles,
    })


def exhaustive_guesses(data: ProblemData, nodes: int, n: int, rng: np.random.Generator):
    """``n`` random guesses: paths through 1-2 random via-points with random timing."""
    tau = np.linspace(0, 1, nodes + 1)
    h = (data.t_final - data.t0) / nodes
    p_end = data.target_end()
    scale = max(1.0, np.hypot(*(p_end - data.start)))
    out = []
    for k in range(n):
        n_via = int(rng.integers(1, 3))
        s_via = np.sort(rng.uniform(0.1, 0.9, n_via))
        pts = [data.start] + [data.start + s * (p_end - data.start) + rng.normal(0, 0.5 * scale, 2)
                              for s in s_via] + [p_end]
        knots = np.concatenate([[0], s_via, [1]])
        warp = np.clip(tau ** rng.uniform(0.4, 2.5), 0, 1)
        X = np.vstack([np.interp(warp, knots, [p[j] for p in pts]) for j in range(2)])
        out.append(guess_from_path(X, h, f"exhaustive{k}"))
    return out
