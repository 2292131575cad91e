"""The continuations of the indirect method: smoothing ``eps`` and obstacle weights.

:func:`~pursuit_ocp.solvers.bvp.solve_indirect` tries the exact speed law first; when
it fails from the seed, :func:`solve_stages` continues in the smoothing ``eps`` of the
speed law (:func:`ramp_eps`, from ``EPS_START`` to ``EPS_END`` times ``v_max``) and,
if even the largest ``eps`` fails, in the obstacle weights first (:func:`ramp_barrier`,
from ``BARRIER_START`` times ``w_b``), then solves with the exact law from the end of
the continuation. The reasons are in the docstring of :mod:`pursuit_ocp.solvers.bvp`.

Every ``solve_bvp`` call goes through :class:`BvpRun`, which keeps the log of the
stages and the last attempt.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from scipy.integrate import solve_bvp

from .pmp import BvpInstance, PMPSystem
from ..model.problem import ProblemData

__all__ = [
    "BvpRun",
    "solve_stages",
    "ramp_barrier",
    "ramp_eps",
    "EPS_START",
    "EPS_END",
    "BARRIER_START",
]

#: Smoothing continuation: first and last eps, as fractions of v_max.
EPS_START, EPS_END = 0.3, 1e-4
#: Barrier-weight continuation: first scale of w_b.
BARRIER_START = 0.05


class BvpRun:
    """The ``solve_bvp`` attempts of one ``solve_indirect`` call: settings, log, last attempt.

    Parameters
    ----------
    tol : float
        ``solve_bvp`` tolerance.
    max_nodes : int
        ``solve_bvp`` mesh limit.
    """

    def __init__(self, tol: float, max_nodes: int):
        self.tol, self.max_nodes = tol, max_nodes
        self.log: list = []
        self.last: tuple[Any, BvpInstance] | None = None  # (solve_bvp's result, instance)

    def attempt(self, prob: BvpInstance, t, z, label: str, barrier_scale=None):
        t_call = time.perf_counter()
        res = solve_bvp(
            prob.fun,
            prob.bc,
            t,
            z,
            fun_jac=prob.fun_jac,
            bc_jac=prob.bc_jac,
            tol=self.tol,
            max_nodes=self.max_nodes,
        )
        ok = res.status == 0 and bool(np.all(np.isfinite(res.y)))
        self.log.append(
            {
                "stage": label,
                "eps": prob.eps,
                "barrier_scale": barrier_scale,
                "status": int(res.status),
                "message": str(res.message),
                "niter": int(res.niter),
                "nodes": int(res.x.size),
                "success": ok,
                "time_s": time.perf_counter() - t_call,
            }
        )
        self.last = (res, BvpInstance(prob.data, prob.system, prob.w.copy(), prob.eps))
        return res, ok


def solve_stages(
    run: BvpRun, data: ProblemData, sysm: PMPSystem, t, z, *, continuation: bool, exact_first: bool
):
    """The exact law from the seed, then (if needed) the continuations and the exact law
    from their end. Returns the result to report, its instance, whether the exact law
    converged, and the last converged smoothed ``(result, instance)`` or None."""
    w_full = data.weights.astype(float)
    exact = BvpInstance(data, sysm, w_full.copy(), 0.0)
    res, ok, smoothed = None, False, None
    if exact_first or not continuation:
        res, ok = run.attempt(exact, t, z, "exact")
    if not ok and continuation:
        prob = BvpInstance(data, sysm, w_full.copy(), EPS_START * data.v_max)
        cur, ok_c = run.attempt(prob, t, z, "smooth")
        if not ok_c and data.n_obstacles:
            cur, ok_c = ramp_barrier(run, prob, t, z, w_full)
        if ok_c:
            cur, ok_c = ramp_eps(run, prob, cur, EPS_START * data.v_max, EPS_END * data.v_max)
        if ok_c:
            smoothed = (cur, BvpInstance(data, sysm, w_full.copy(), prob.eps))
            res, ok = run.attempt(exact, cur.x, cur.y, "exact")
    if ok:
        res, prob = res, exact
    elif smoothed is not None:
        res, prob = smoothed
    else:
        assert run.last is not None  # an attempt always ran
        res, prob = run.last
    return res, prob, ok, smoothed


def ramp_barrier(run: BvpRun, prob: BvpInstance, t, z, w_full, max_stages: int = 20):
    """Raise the obstacle weights from BARRIER_START * w_b to w_b (adaptive steps)."""
    m = prob.data.n_obstacles

    def solve_at(scale, t, z):
        prob.w = w_full.copy()
        prob.w[3 : 3 + m] *= scale
        return run.attempt(prob, t, z, "barrier", barrier_scale=scale)

    scale = BARRIER_START
    while True:
        cur, ok = solve_at(scale, t, z)
        if ok or scale < 0.01:
            break
        scale *= 0.1
    if ok:
        step = math.log(1 / scale) / 3
        for _ in range(max_stages):
            if scale >= 1.0:
                break
            trial = min(1.0, scale * math.exp(step))
            res, ok_t = solve_at(trial, cur.x, cur.y)
            if ok_t:
                cur, scale = res, trial
                step *= 1.5
            else:
                step *= 0.3
                if step < 1e-3:
                    break
    prob.w = w_full.copy()
    return cur, ok and scale >= 1.0


def ramp_eps(run: BvpRun, prob: BvpInstance, cur, eps0, eps1, max_stages: int = 20):
    """Lower eps from eps0 to eps1 geometrically, shrinking the step on failure."""
    eps = eps0
    step = math.log(eps0 / eps1) / 3
    for _ in range(max_stages):
        if eps <= eps1 * (1 + 1e-9):
            break
        prob.eps = trial = max(eps1, eps * math.exp(-step))
        res, ok = run.attempt(prob, cur.x, cur.y, "smooth")
        if ok:
            cur, eps = res, trial
            step *= 1.5
        else:
            step *= 0.3
            if step < 1e-3:
                break
    prob.eps = eps
    return cur, eps <= eps1 * (1 + 1e-9)
