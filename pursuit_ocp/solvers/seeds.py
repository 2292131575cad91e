"""Seeds of the indirect method: a mesh and an augmented-state guess ``(x, y, lam1, lam2)``.

Seeding
    From a direct plan: states from the plan's nodes; costates from the NLP multipliers of
    the dynamics constraints ``X_{k+1} - X_k - h f(X_k, u_k) = 0``. With CasADi's sign
    (Lagrangian ``J + mu.g``) and the cost carrying the factor h, ``mu_k`` approximates the
    paper-convention costate at the *end* of interval k, ``lam(t_{k+1}) ~ lam_dyn[:, k]``,
    with no 1/h scaling. Measured on Ex. 2a against ``|lam| = w_v/(v_max - v_k)`` along
    ``theta_k`` (valid at interval midpoints, O(h^2)): the error of ``lam(t_{k+1/2}) ~
    lam_dyn_k`` is O(h) (0.069, 0.035, 0.017 at N = 50, 100, 200), that of ``lam(t_{k+1}) ~
    lam_dyn_k`` O(h^2) (1.9e-3, 4.7e-4, 1.2e-4). ``lam(t_0)`` is extrapolated linearly.
    Cold start: the paper's straight line at constant speed ``L/T`` with constant costates
    pointing at the target, ``|lam| = w_v/(v_max - L/T)``.
"""

from __future__ import annotations

from typing import Union

import numpy as np

from ..errors import SolverError
from ..model.problem import ProblemData
from ..model.solution import PlanResult
from .base import DirectPlan, RawSolution

__all__ = ["seed_from_plan", "straight_line_seed"]


def straight_line_seed(data: ProblemData, n: int = 51):
    """The paper's cold start: straight line at speed L/T, constant costates to the target.

    Returns
    -------
    t : ndarray (n,)
    z : ndarray (4, n)
        ``(x, y, lam1, lam2)``; ``|lam| = w_v / (v_max - L/T)`` along the chord.
    """
    t = np.linspace(data.t0, data.t_final, n)
    p_end = data.target_end()
    chord = p_end - data.start
    L = float(np.hypot(*chord))
    span = data.t_final - data.t0
    speed = min(L / span, 0.95 * data.v_max)
    direction = chord / L if L > 1e-12 else np.array([1.0, 0.0])
    lam = data.w_v / (data.v_max - speed) * direction
    tau = (t - data.t0) / span
    X = data.start[:, None] + chord[:, None] * tau
    return t, np.vstack([X, np.repeat(lam[:, None], n, axis=1)])


def seed_from_plan(
    data: ProblemData, seed: Union[PlanResult, RawSolution], *, max_points: int = 401
):
    """Mesh and augmented-state guess from a direct (or earlier indirect) solution.

    Costates: from ``lam_dyn`` of a :class:`RawSolution` (``lam(t_{k+1}) ~ lam_dyn[:, k]``,
    see the module docstring); from ``PlanResult.costates`` when present (an indirect
    plan); else ``w_v/(v_max - v)`` along the heading. The guess is resampled onto
    ``[data.t0, data.t_final]`` when the seed's grid differs (a shifted horizon) or has
    more than ``max_points`` points.

    Returns
    -------
    t : ndarray (n,)
    z : ndarray (4, n)
    """
    if isinstance(seed, PlanResult):
        raw = seed.raw if isinstance(seed, DirectPlan) and seed.method == "direct" else None
        if isinstance(raw, RawSolution):
            seed = raw
        elif seed.trajectory is None:
            raise SolverError("seed: the seed plan has no trajectory")
    if isinstance(seed, RawSolution):
        N = seed.V.size
        t = np.linspace(data.t0, data.t_final, N + 1)
        X = seed.X
        lam = np.empty((2, N + 1))
        lam[:, 1:] = seed.lam_dyn
        lam[:, 0] = 2 * seed.lam_dyn[:, 0] - seed.lam_dyn[:, 1] if N > 1 else seed.lam_dyn[:, 0]
        z = np.vstack([X, lam])
    else:
        tr = seed.trajectory
        assert tr is not None  # checked above
        t = tr.t
        if seed.costates is not None:
            lam = np.asarray(seed.costates, float).T
        else:
            mag = data.w_v / (data.v_max - np.clip(tr.v, 0, 0.999 * data.v_max))
            lam = mag * np.vstack([np.cos(tr.theta), np.sin(tr.theta)])
        z = np.vstack([tr.x, tr.y, lam])
    span_ok = abs(t[0] - data.t0) < 1e-9 and abs(t[-1] - data.t_final) < 1e-9
    if not span_ok or t.size > max_points:
        n = int(np.clip(t.size, 21, max_points))
        tn = np.linspace(data.t0, data.t_final, n)
        z = np.vstack([np.interp(tn, t, row) for row in z])
        t = tn
    return t, z
