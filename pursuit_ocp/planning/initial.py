"""Initial guesses for the multi-start search over homotopy classes.

The problem is multi-modal: each obstacle near the route can be passed on
either side, and the pursuer may wait (slow early) or hurry (arrive early).
:func:`homotopy_guesses` builds one guess per combination that matters:
obstacles that never come near the straight route are not branched on, so
the number of starts does not grow with far-away clutter.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..model.problem import ProblemData

__all__ = [
    "Guess",
    "homotopy_guesses",
    "relevant_obstacles",
    "guess_from_path",
    "guesses_from_paths",
]

#: Time profiles s(tau) of progress along the path, tau in [0, 1].
TIMINGS = {
    "steady": lambda tau: tau,
    "wait": lambda tau: np.clip((tau - 0.35) / 0.65, 0.0, 1.0),
    "hurry": lambda tau: np.clip(tau / 0.65, 0.0, 1.0),
}


@dataclass(frozen=True)
class Guess:
    """An initial guess: positions ``X`` (2, N+1) m, speeds ``V`` and headings
    ``Theta`` (N,), and a label saying which class it stands for."""

    X: np.ndarray
    V: np.ndarray
    Theta: np.ndarray
    label: str


def guess_from_path(X: np.ndarray, h: float, label: str) -> Guess:
    """Controls that drive the node positions ``X`` (2, N+1) with step ``h`` (s)."""
    return guesses_from_paths(X[None], h, [label])[0]


def guesses_from_paths(X: np.ndarray, h: float, labels: list[str]) -> list[Guess]:
    """:func:`guess_from_path` of each of the paths ``X`` (k, 2, N+1), in one pass (a
    multi-start search builds two dozen at every replan that needs one)."""
    dX = np.diff(X, axis=-1)
    V = np.hypot(dX[:, 0], dX[:, 1]) / h
    Theta = np.arctan2(dX[:, 1], dX[:, 0])
    # Where the guess stands still its heading is arbitrary: borrow the next one.
    moving = V > 1e-9
    idx = np.maximum.accumulate(np.where(moving, np.arange(V.shape[1]), -1), axis=1)
    idx = np.where(idx < 0, np.argmax(moving, axis=1)[:, None], idx)
    any_moving = np.any(moving, axis=1, keepdims=True)
    Theta = np.where(any_moving, np.take_along_axis(Theta, idx, axis=1), Theta)
    Theta = np.unwrap(Theta, axis=1)
    return [Guess(X=X[j], V=V[j], Theta=Theta[j], label=lab) for j, lab in enumerate(labels)]


def _straight(data: ProblemData, tau: np.ndarray) -> np.ndarray:
    p_end = data.target_end()
    return data.start[:, None] + (p_end - data.start)[:, None] * tau


def relevant_obstacles(data: ProblemData, n_samples: int = 201) -> list[tuple[int, float, float]]:
    """Obstacles that come near the straight constant-speed route.

    Returns
    -------
    list of (index, clearance_m, time_s)
        Sorted by clearance (closest first): the minimum over the horizon of
        centre distance minus margin, and when it occurs. Only obstacles whose
        clearance is below ``max(margin, 0.5 m)`` plus a speed-dependent
        allowance are listed.
    """
    tau = np.linspace(0.0, 1.0, n_samples)
    t = data.t0 + tau * (data.t_final - data.t0)
    route = _straight(data, tau).T
    found = []
    for i, pos in enumerate(data.obstacle_positions(t)):
        dist = np.hypot(*(route - pos).T) - data.margins[i]
        j = int(np.argmin(dist))
        allowance = max(data.margins[i], 0.5) + 0.1 * data.v_max * (data.t_final - data.t0) / 2
        if dist[j] < allowance:
            found.append((i, float(dist[j]), float(t[j])))
    return sorted(found, key=lambda r: r[1])


def homotopy_guesses(
    data: ProblemData, nodes: int, *, max_starts: int = 24, max_branching: int = 3, seed: int = 0
) -> list[Guess]:
    """Initial guesses covering the homotopy classes that can matter.

    For the (at most ``max_branching``) closest relevant obstacles every
    left/right combination is tried, each with the timing profiles of
    :data:`TIMINGS`; a straight line starts the list. Remaining starts, up to
    ``max_starts``, are random lateral detours (seeded, so reproducible).

    Parameters
    ----------
    data : ProblemData
    nodes : int
        N.
    max_starts, max_branching : int
    seed : int
        Seed of the random detours.

    Returns
    -------
    list of Guess, at most ``max_starts`` long.
    """
    N = nodes
    h = (data.t_final - data.t0) / N
    tau_nodes = np.linspace(0.0, 1.0, N + 1)
    p_end = data.target_end()
    chord = p_end - data.start
    length = float(np.hypot(*chord))
    normal = np.array([-chord[1], chord[0]]) / length if length > 1e-9 else np.array([0.0, 1.0])
    span = data.t_final - data.t0

    relevant = relevant_obstacles(data)[:max_branching]
    guesses = []
    # What does not depend on the side or the timing, once per relevant obstacle: where
    # it is at its closest approach, and the shape of the detour round it.
    around = []
    for i, _, t_star in relevant:
        obs = np.asarray(data.obstacles[i](np.array([t_star])))[0]  # this one's, not all
        tau_star = (t_star - data.t0) / span
        width = max(0.18, 2.5 * data.margins[i] / max(data.v_max, 1e-6) / span)
        bump = np.exp(-0.5 * ((tau_nodes - tau_star) / width) ** 2)
        bump *= np.minimum(1.0, np.minimum(tau_nodes, 1 - tau_nodes) / 0.05)
        around.append((obs, tau_star, 1.4 * data.margins[i] + 0.15, bump))

    for timing in TIMINGS:
        straight = _straight(data, TIMINGS[timing](tau_nodes))
        laterals = []
        for obs, tau_star, _, _ in around:
            base = data.start + chord * TIMINGS[timing](np.array([tau_star]))[0]
            laterals.append(float(np.dot(obs - base, normal)))
        paths, labels = [], []
        for sides in itertools.product((1.0, -1.0), repeat=len(relevant)):
            X = straight
            for (_, _, clearance, bump), lateral, side in zip(around, laterals, sides):
                # Go round the obstacle: its lateral position plus a clearance.
                X = X + np.outer(normal, (lateral + side * clearance) * bump)
            paths.append(X)
            labels.append(timing + "".join("L" if s > 0 else "R" for s in sides))
        guesses += guesses_from_paths(np.array(paths), h, labels)  # product() yields >= 1
    if not relevant:
        guesses = [guess_from_path(_straight(data, TIMINGS["steady"](tau_nodes)), h, "steady")]
    rng = np.random.default_rng(seed)
    while len(guesses) < max_starts and relevant:
        offset = rng.uniform(-1.5, 1.5) * max(1.0, data.margins.max(initial=0.5) * 2)
        centre = rng.uniform(0.2, 0.8)
        bump = np.sin(np.pi * tau_nodes) ** 2 * np.exp(-(((tau_nodes - centre) / 0.3) ** 2))
        timing = list(TIMINGS)[rng.integers(len(TIMINGS))]
        X = _straight(data, TIMINGS[timing](tau_nodes)) + np.outer(normal, offset * bump)
        guesses.append(guess_from_path(X, h, f"random{len(guesses)}"))
    return guesses[:max_starts]
