"""Random closed-loop missions, shared by tests and benchmarks.

Targets turn (an arc, or straight then an arc); obstacles are static, move
straight, accelerate, stop (a moving segment then a static one) or start
(static, then moving), timed to come near the straight route. Scenarios are
built as dicts and go through the public loader, as a user's would; the
controller and robot use their defaults (default noise) except for the seed.
"""
from __future__ import annotations

import numpy as np

from pursuit_ocp import Scenario, scenario_from_dict


def _target(rng, T):
    speed = float(rng.uniform(0.1, 0.35))
    heading = float(rng.uniform(0, 360))
    turn = float(rng.choice([-1, 1]) * rng.uniform(5, 20))
    start = rng.uniform(-1, 1, 2).tolist()
    if rng.random() < 0.5:
        return {"type": "arc", "start": start, "speed": speed, "heading_deg": heading,
                "turn_rate_deg": turn}
    t1 = float(rng.uniform(0.2, 0.6) * T)
    return {"type": "phases", "start": start, "segments": [
        {"duration": t1, "motion": {"type": "linear", "speed": speed, "heading_deg": heading}},
        {"duration": T, "motion": {"type": "arc", "speed": speed, "heading_deg": heading,
                                   "turn_rate_deg": turn}}]}


def _obstacle(rng, near, t_near, T):
    """A motion law passing (about) ``near`` at time ``t_near``; returns (law, kind)."""
    kind = rng.choice(["static", "linear", "accelerating", "stopping", "starting"])
    speed = float(rng.uniform(0.1, 0.6))
    heading = float(rng.uniform(0, 2 * np.pi))
    u = np.array([np.cos(heading), np.sin(heading)])
    deg = float(np.degrees(heading))
    if kind == "static":
        return {"type": "static", "position": near.tolist()}, kind
    if kind == "linear":
        return {"type": "linear", "start": (near - speed * t_near * u).tolist(),
                "speed": speed, "heading_deg": deg}, kind
    if kind == "accelerating":
        acc = float(rng.uniform(0.02, 0.08))
        s = speed * t_near + 0.5 * acc * t_near ** 2
        return {"type": "linear", "start": (near - s * u).tolist(), "speed": speed,
                "heading_deg": deg, "acceleration": acc}, kind
    move = float(rng.uniform(0.3, 0.8) * T)
    if kind == "stopping":                  # moves, then stops on the route
        return {"type": "phases", "start": (near - speed * min(move, t_near) * u).tolist(),
                "segments": [{"duration": min(move, t_near), "motion": {
                    "type": "linear", "speed": speed, "heading_deg": deg}},
                    {"duration": T, "motion": {"type": "static"}}]}, kind
    wait = float(rng.uniform(0.1, 0.5) * t_near)   # waits, then moves across the route
    return {"type": "phases", "start": (near - speed * (t_near - wait) * u).tolist(),
            "segments": [{"duration": wait, "motion": {"type": "static"}},
                         {"duration": T, "motion": {"type": "linear", "speed": speed,
                                                    "heading_deg": deg}}]}, kind


def random_mission(rng: np.random.Generator, name: str = "random-mission",
                   nodes: int = 40, max_starts: int = 8) -> Scenario:
    """One random closed-loop scenario (1-3 obstacles, T_int 5-9 s)."""
    T = float(rng.uniform(5, 9))
    v_max = float(rng.uniform(1.0, 1.8))
    while True:
        target = _target(rng, T)
        start = np.asarray(target["start"]) + rng.uniform(1.0, 0.45 * v_max * T) * \
            np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a)])
        base = {"name": name, "mission": {"t_int": T},
                "pursuer": {"start": start.tolist(), "v_max": v_max, "heading_deg":
                            float(rng.uniform(0, 360))},
                "weights": {"w_d": float(rng.uniform(0.2, 1.0)), "w_v": 1.0, "w_b": 0.8},
                "target": {"motion": target}, "obstacles": [],
                "solver": {"nodes": nodes, "max_starts": max_starts},
                "controller": {"mode": "shrinking"},
                "robot": {"seed": int(rng.integers(0, 2 ** 31))}}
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
            trial = {**base, "controller": {}, "obstacles": [
                {"name": "probe", "margin": margin, "motion": motion}]}
            try:
                pos = scenario_from_dict(trial).obstacles[0].motion.position(tt)
            except Exception:
                continue
            # Clear of the start, and of the target over the last 30 % of the mission.
            if np.hypot(*(pos[0] - start)) < margin + 0.4:
                continue
            if np.min(np.hypot(*(pos[140:] - p_tar[140:]).T)) < margin + 0.4:
                continue
            base["obstacles"].append({"name": f"obs{len(base['obstacles'])}", "margin": margin,
                                      "w_b": float(rng.uniform(0.5, 1.5)), "motion": motion})
        if base["obstacles"]:
            try:
                return scenario_from_dict(base)
            except Exception:
                continue
