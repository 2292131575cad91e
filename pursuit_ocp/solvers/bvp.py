"""Indirect method: Pontryagin's principle as a two-point BVP, solved by ``solve_bvp``.

The optimality system (costate convention, control law, augmented system) is
derived in :mod:`pursuit_ocp.solvers.pmp`; this module solves its boundary value
problem from a seed.

The kink at ``v = 0`` (choice and reason)
    The exact law ``max(0, v_u)`` makes the right-hand side Lipschitz but not differentiable
    where the pursuer starts or stops waiting. Newton (inside ``solve_bvp``) on such a
    piecewise-smooth system still converges locally (semismooth Newton) and it does from a
    good seed, so the exact law is tried first: when it converges the result *is* the
    PMP solution, with no smoothing error (from direct seeds at N = 25 or 50 it converged
    on all 12 random scenarios tried, 6 of which wait). When it fails, a smooth maximum is used,
    ``v_eps = (v_u + sqrt(v_u^2 + eps^2))/2`` (evaluated in a cancellation-free form, so it
    is also safe as ``|lam| -> 0``, ``v_u -> -inf``), with a continuation ``eps`` from
    ``0.3 v_max`` down to ``1e-4 v_max`` (geometric steps, growing by 1.5 on success and
    shrunk to 0.3 on failure), and a final solve with the exact law from the last smoothed
    solution; only that exact solution counts as converged (a smoothed-only result is
    reported as ``smoothed_only``, not success). Smoothing was chosen
    over detecting the switching structure because the number and order of waiting
    intervals is not known in advance (and can change along a continuation), whereas the
    smoothed problems are a family of smooth BVPs that tend to the exact one. If even the
    smoothed problem fails at the largest ``eps``, the obstacle weights are ramped up
    from ``0.05 w_b`` (or ``0.005 w_b``; adaptive steps) at that ``eps`` first. This helps
    a seed that stays clear of the obstacles or barely crosses a margin; a seed that
    passes through an obstacle is usually beyond repair, since ``1/g`` is singular on
    the margin and no continuation moves a path across it (seed from a direct plan then).

Seeds: :mod:`pursuit_ocp.solvers.seeds` (from a direct plan, or the paper's cold start).
The continuations: :mod:`pursuit_ocp.solvers.bvp_continuation`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from ..errors import SolverError
from .base import RawSolution
from .seeds import seed_from_plan, straight_line_seed
from .bvp_continuation import BvpRun, solve_stages
from .pmp import BvpInstance, mesh_reference, pmp_system
from ..model.problem import ProblemData
from ..model.solution import PlanResult, SolverStats, Trajectory

__all__ = ["IndirectPlan", "solve_indirect", "COSTATE_CONVENTION"]

#: solve_bvp status codes -> status words.
_BVP_STATUS = {0: "converged", 1: "max_nodes", 2: "singular_jacobian", 3: "bc_tolerance"}
#: Output grid: mesh intervals are subdivided to at most horizon / OUTPUT_SAMPLES.
OUTPUT_SAMPLES = 400
#: How to read :attr:`PlanResult.costates` of an indirect plan.
COSTATE_CONVENTION = (
    "paper (maximum principle): heading = atan2(lam2, lam1), "
    "lam = -(multiplier of PursuitProblem.hamiltonian)"
)


@dataclass(frozen=True, kw_only=True)
class IndirectPlan(PlanResult):
    """A :class:`~pursuit_ocp.model.solution.PlanResult` of the indirect method
    (``method='indirect'``), with what ``solve_bvp`` returned.

    Attributes
    ----------
    bvp : scipy.optimize.OptimizeResult
        scipy's result of the last counted solve: ``bvp.x`` the mesh (s), ``bvp.y`` the
        augmented state ``(x, y, lam1, lam2)`` (4, M) (m, costates in the paper's
        convention), ``bvp.sol`` the dense C1 interpolant.
    mesh : ndarray, shape (M,)
        The final mesh, s (``bvp.x``).
    eps : float
        The smoothing of the speed law in the reported solution, m/s (0 = the exact law).
    stages : tuple of dict
        The continuation log, one per ``solve_bvp`` call: ``stage`` ('exact', 'smooth',
        'barrier'), ``eps`` (m/s), ``barrier_scale`` (of w_b, or None), ``status``,
        ``message``, ``niter``, ``nodes``, ``success``, ``time_s`` (s).
    seed_time_s : float
        Seconds spent building the seed (mesh and costate guess).
    costate_convention : str
        How to read ``costates`` (:data:`COSTATE_CONVENTION`).
    """

    bvp: Any
    mesh: np.ndarray
    eps: float
    stages: tuple
    seed_time_s: float
    costate_convention: str = COSTATE_CONVENTION


def _output_grid(mesh: np.ndarray, span: float) -> np.ndarray:
    """The mesh with intervals longer than span / OUTPUT_SAMPLES subdivided evenly."""
    h_max = span / OUTPUT_SAMPLES
    pieces = [mesh[:1]]
    for a, b in zip(mesh[:-1], mesh[1:]):
        k = max(1, int(math.ceil((b - a) / h_max - 1e-9)))
        pieces.append(np.linspace(a, b, k + 1)[1:])
    return np.concatenate(pieces)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)


def _cost_and_margins(prob: BvpInstance, sol, grid: np.ndarray):
    """J by 5-point Gauss-Legendre on every interval of ``grid`` (dense solution
    ``sol.sol``), and the smallest margin value ``g`` seen on the same points."""
    a, b = grid[:-1], grid[1:]
    half = 0.5 * (b - a)
    tq = (0.5 * (a + b))[:, None] + half[:, None] * _GL_X[None, :]
    wq = (half[:, None] * _GL_W[None, :]).ravel()
    tq = tq.ravel()
    tt = np.concatenate([tq, grid])
    zq = sol.sol(tt)
    v, th = prob.controls(zq)
    tar, obs = mesh_reference(prob.data, tt)
    sysm, data = prob.system, prob.data
    n = tt.size
    L = np.asarray(
        sysm.problem.running_cost.map(n)(
            zq[0:2], np.vstack([v, th]), tar, obs, data.margins, data.weights
        )
    ).ravel()
    J = float(np.dot(wq, L[: tq.size]))
    g_min = np.inf
    if data.n_obstacles:
        g = np.asarray(sysm.problem.margins.map(n)(zq[0:2], obs, data.margins))
        g_min = float(np.min(g))
    return J, g_min


def solve_indirect(
    data: ProblemData,
    *,
    seed: Union[PlanResult, RawSolution, None] = None,
    tol: float = 1e-6,
    max_nodes: int = 2000,
    cold: bool = False,
    continuation: bool = True,
    exact_first: bool = True,
) -> IndirectPlan:
    """Solve the PMP boundary value problem of eq. (9) with ``scipy.integrate.solve_bvp``.

    Parameters
    ----------
    data : ProblemData
    seed : PlanResult or RawSolution
        A direct plan (states and NLP multipliers, e.g. of
        :func:`~pursuit_ocp.planning.multistart.plan_direct`) or an earlier indirect
        plan; required unless ``cold``.
    tol : float
        ``solve_bvp`` tolerance (relative collocation residual; also the BC tolerance).
    max_nodes : int
        ``solve_bvp`` mesh limit.
    cold : bool
        Ignore ``seed`` and start from the paper's straight line (:func:`straight_line_seed`).
    continuation : bool
        When the exact law fails from the seed, continue in the smoothing ``eps`` (and, if
        needed, in the obstacle weights); see the module docstring.
    exact_first : bool
        Try the exact law from the seed before any continuation (default). False goes
        straight to the smoothing continuation (then the exact law), e.g. to test it.

    Returns
    -------
    IndirectPlan
        ``method='indirect'``; ``trajectory`` on the final mesh, intervals subdivided to at
        most horizon/400 (instantaneous samples, not piecewise constant); ``costates``
        (n, 2) in the paper's convention on the same grid; ``cost`` J integrated densely
        (Gauss-Legendre on the dense solution); ``success`` when ``solve_bvp`` converged
        (status 0) with the exact law and the solution keeps every margin; ``status``
        'converged', or 'max_nodes', 'singular_jacobian', 'bc_tolerance',
        'margin_violated', 'smoothed_only', 'nonfinite'; ``bvp`` (scipy's result,
        ``bvp.sol`` the dense C1 interpolant), ``mesh``, ``eps`` (0 = exact law),
        ``stages`` (the continuation log).

    Raises
    ------
    SolverError
        For an empty horizon, or no ``seed`` without ``cold``.
    """
    if not data.t_final > data.t0:
        raise SolverError(f"empty horizon: t0={data.t0} >= t_final={data.t_final}")
    if seed is None and not cold:
        raise SolverError(
            "seed is required unless cold=True (seed with a direct plan, "
            "pursuit_ocp.planning.multistart.plan_direct)"
        )
    sysm, build_time = pmp_system(data.n_obstacles)
    t_seed = time.perf_counter()
    t, z, seed_kind = _seed(data, seed, cold)
    t_start = time.perf_counter()
    seed_time = t_start - t_seed
    run = BvpRun(tol, max_nodes)
    res, prob, ok, smoothed = solve_stages(
        run, data, sysm, t, z, continuation=continuation, exact_first=exact_first
    )
    solve_time = time.perf_counter() - t_start
    return _indirect_plan(
        run.log,
        res,
        prob,
        ok=ok,
        smoothed=smoothed is not None,
        seed_kind=seed_kind,
        times=(solve_time, build_time, seed_time),
    )


def _seed(data: ProblemData, seed: Union[PlanResult, RawSolution, None], cold: bool):
    """The mesh and augmented state to start from, and what they came from."""
    if cold:
        t, z = straight_line_seed(data)
        seed_kind = "straight line"
    else:
        assert seed is not None  # checked by solve_indirect
        t, z = seed_from_plan(data, seed)
        seed_kind = "seed"
    return t, z, seed_kind


def _indirect_plan(
    log: list, res, prob: BvpInstance, *, ok: bool, smoothed: bool, seed_kind: str, times: tuple
) -> IndirectPlan:
    """The plan of the reported ``solve_bvp`` result: trajectory on the output grid,
    dense cost, status. ``times`` = (solve, build, seed) seconds."""
    solve_time, build_time, seed_time = times
    data = prob.data
    iterations = sum(s["niter"] for s in log)
    if np.all(np.isfinite(res.y)):
        grid = _output_grid(res.x, data.t_final - data.t0)
        zg = res.sol(grid)
        v, th = prob.controls(zg)
        traj = Trajectory(t=grid, x=zg[0], y=zg[1], v=v, theta=np.unwrap(th))
        cost, g_min = _cost_and_margins(prob, res, grid)
        costates = zg[2:4].T.copy()
    else:
        traj, cost, g_min, costates = None, float("nan"), -np.inf, None
    status, success, message = _verdict(
        log,
        res,
        prob,
        ok=ok,
        planned=traj is not None,
        smoothed=smoothed,
        keeps_margins=g_min > 0 and np.isfinite(cost),
        seed_kind=seed_kind,
    )
    stats = SolverStats(
        name="solve_bvp",
        status=status,
        iterations=iterations,
        solve_time_s=solve_time,
        build_time_s=build_time,
    )
    return IndirectPlan(
        success=success,
        status=status,
        message=message,
        method="indirect",
        trajectory=traj,
        cost=cost,
        stats=stats,
        costates=costates,
        bvp=res,
        mesh=res.x,
        eps=prob.eps,
        stages=tuple(log),
        seed_time_s=seed_time,
    )


def _verdict(
    log: list,
    res,
    prob: BvpInstance,
    *,
    ok: bool,
    planned: bool,
    smoothed: bool,
    keeps_margins: bool,
    seed_kind: str,
) -> tuple[str, bool, str]:
    """``(status, success, message)`` of an indirect solve."""
    success = False
    last = log[-1]
    if ok and planned and keeps_margins:
        status, success = "converged", True
        message = (
            f"solve_bvp converged from the {seed_kind} ({len(log)} stage(s), "
            f"{res.x.size} mesh nodes, max rms residual {np.max(res.rms_residuals):.1e})"
        )
    elif ok and planned:
        status = "margin_violated"
        message = "the BVP solution enters an obstacle margin"
    elif smoothed:
        status = "smoothed_only"
        message = (
            f"only the smoothed law (eps = {prob.eps:.2g} m/s) converged; the exact "
            f"law failed from it: {last['message']}"
        )
    elif not planned:
        status = "nonfinite"
        message = f"solve_bvp produced non-finite values from the {seed_kind}"
    else:
        status = (
            _BVP_STATUS.get(res.status, f"status_{res.status}")
            if res.status != 0
            else "continuation_incomplete"
        )
        message = (
            f"solve_bvp did not converge from the {seed_kind}: {last['message']} "
            f"(last stage {last['stage']}, eps = {last['eps']:.2g}, "
            f"barrier scale {last['barrier_scale'] or 1:.2g})"
        )
    return status, success, message
