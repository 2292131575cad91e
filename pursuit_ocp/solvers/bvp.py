"""Indirect method: Pontryagin's principle as a two-point BVP, solved by ``solve_bvp``.

Everything is derived symbolically from :class:`~pursuit_ocp.problem.PursuitProblem`
with CasADi; nothing of the model is retyped here.

Costate convention
    The paper's (maximum principle): ``H_pmp(p, lam, u) = -H(p, -lam, u)`` where ``H = L +
    lam.f`` is :attr:`PursuitProblem.hamiltonian` (minimum principle). So the reported
    ``lam`` is minus the minimum-principle multiplier, it points along the heading
    (``theta = atan2(lam2, lam1)``) and obeys the paper's eq. (9),
    ``lam' = -dH_pmp/dp`` (= ``+dH/dp``).

Control law (from H's derivatives, verified when the functions are built)
    * Heading: ``dH_pmp/dtheta`` is a sinusoid ``A cos(theta) + B sin(theta)`` (f is linear
      in ``(cos, sin)``); ``A`` and ``B`` are read off it at ``theta = 0, pi/2`` (speed 1)
      and the maximiser of H is ``theta* = atan2(A, -B)`` (the root where
      ``d2H/dtheta2 < 0``).
    * Speed: at ``theta*``, ``dH_pmp/dv`` is affine in ``r = 1/(v_max - v)``; writing it
      as ``alpha + beta r`` (``beta = d/dr``) gives the stationary point
      ``v_u = v_max + beta/alpha``, and since H is concave in v the maximiser over the
      admissible ``[0, v_max)`` is ``v* = max(0, v_u)``. For eq. (5) these reduce to eq. (8),
      ``v_u = v_max - w_v/|lam|``; the projection on ``v >= 0`` is the part eq. (8) leaves
      out: where ``|lam| < w_v/v_max`` the optimal pursuer waits.
    The structural assumptions (sinusoid in theta, affine in r, concave in v) are checked
    numerically at random points when the functions are built, so a change of the model that
    breaks them fails loudly instead of giving a wrong law.

Augmented system
    ``z = (x, y, lam1, lam2)``, ``z' = (f(p, u*), -dH_pmp/dp |_{u*})``, with
    ``p(t0) = start`` and ``p(T) = p_tar(T)`` (the costates are free at both ends). The
    CasADi functions take columns ``(z, p_tar, P_obs, d, w)`` and are mapped over the mesh
    (``Function.map``); target and obstacle laws are evaluated numerically at the mesh
    times. ``fun_jac`` (shape (4, 4, M)) and ``bc_jac`` are CasADi's exact Jacobians of the
    composite (chain rule through the control law included).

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

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Union

import casadi as ca
import numpy as np
from scipy.integrate import solve_bvp

from .transcription import RawSolution
from ..model.problem import ProblemData, PursuitProblem
from ..model.solution import PlanResult, SolverStats, Trajectory

__all__ = ["PMPSystem", "pmp_system", "solve_indirect", "cross_check", "certify",
           "seed_from_plan", "straight_line_seed"]

#: Smoothing continuation: first and last eps, as fractions of v_max.
EPS_START, EPS_END = 0.3, 1e-4
#: Barrier-weight continuation: first scale of w_b.
BARRIER_START = 0.05
#: solve_bvp status codes -> status words.
_BVP_STATUS = {0: "converged", 1: "max_nodes", 2: "singular_jacobian", 3: "bc_tolerance"}
#: Output grid: mesh intervals are subdivided to at most horizon / OUTPUT_SAMPLES.
OUTPUT_SAMPLES = 400


class PMPSystem:
    """The optimality system of eq. (5) for ``n_obstacles`` obstacles, as CasADi functions.

    All functions take columns (one time point) and are mapped over meshes by the solver.
    ``w = (w_d, w_v, v_max, w_b_1..m)`` as in :class:`PursuitProblem`; costates in the
    paper's convention (see the module docstring).

    Attributes
    ----------
    problem : PursuitProblem
    hamiltonian : casadi.Function
        ``(p, lam, u, p_tar, P_obs, d, w) -> H_pmp``, the paper's eq. (7).
    costate_rhs : casadi.Function
        ``(p, lam, u, p_tar, P_obs, d, w) -> lam' = -dH_pmp/dp`` at a given control.
    controls : casadi.Function
        ``(lam, w) -> (v, theta)``, the exact law ``v = max(0, v_u)``.
    controls_smooth : casadi.Function
        ``(lam, w, eps) -> (v, theta)`` with the smooth maximum.
    speed_unprojected : casadi.Function
        ``(lam, w) -> v_u``, the stationary point of H in v (eq. (8), may be negative).
    rhs, jac : casadi.Function
        ``(z, p_tar, P_obs, d, w) -> z'`` (4,) and ``dz'/dz`` (4, 4), exact law.
    rhs_smooth, jac_smooth : casadi.Function
        Same with a trailing ``eps`` input.
    bc, bc_jac : casadi.Function
        ``(za, zb, p0, pT) -> residual`` (4,) and ``(d/dza, d/dzb)`` (4, 4) each.
    build_time_s : float
    """

    def __init__(self, n_obstacles: int):
        t_build = time.perf_counter()
        m = self.n_obstacles = int(n_obstacles)
        self.problem = prob = PursuitProblem(m)
        p = ca.SX.sym("p", 2)
        lam = ca.SX.sym("lam", 2)
        u = ca.SX.sym("u", 2)
        p_tar = ca.SX.sym("p_tar", 2)
        P_obs = ca.SX.sym("P_obs", 2, m)
        d = ca.SX.sym("d", m)
        w = ca.SX.sym("w", 3 + m)
        eps = ca.SX.sym("eps")
        r = ca.SX.sym("r")
        v, theta = u[0], u[1]
        v_max = w[2]
        data_in = [p_tar, P_obs, d, w]
        data_names = ["p_tar", "P_obs", "d", "w"]

        # Paper's Hamiltonian from the project's minimum-principle one.
        H = -prob.hamiltonian(p, -lam, u, p_tar, P_obs, d, w)
        self.hamiltonian = ca.Function("H_pmp", [p, lam, u] + data_in, [H],
                                       ["p", "lam", "u"] + data_names, ["H"])
        lam_dot_u = -ca.gradient(H, p)
        self.costate_rhs = ca.Function("lam_dot", [p, lam, u] + data_in, [lam_dot_u],
                                       ["p", "lam", "u"] + data_names, ["lam_dot"])

        # Heading: dH/dtheta = A cos(theta) + B sin(theta)  ->  maximiser atan2(A, -B).
        H_th = ca.gradient(H, theta)
        A = ca.substitute(H_th, ca.vertcat(v, theta), ca.vertcat(1, 0))
        B = ca.substitute(H_th, ca.vertcat(v, theta), ca.vertcat(1, math.pi / 2))
        theta_star = ca.atan2(A, -B)
        # Speed: dH/dv at theta*, as a function of r = 1/(v_max - v), is alpha + beta r.
        H_v = ca.substitute(ca.gradient(H, v), theta, theta_star)
        E = ca.substitute(H_v, v, v_max - 1 / r)
        beta_r = ca.jacobian(E, r)
        beta = ca.substitute(beta_r, r, 1)
        alpha = ca.substitute(E - beta_r * r, r, 1)
        v_u = v_max + beta / alpha           # root of alpha + beta / (v_max - v) = 0
        v_exact = ca.fmax(0, v_u)
        # Smooth max (v_u + sqrt(v_u^2 + eps^2)) / 2, without cancellation for v_u << 0.
        s = ca.sqrt(v_u * v_u + eps * eps)
        v_smooth = ca.if_else(v_u >= 0, 0.5 * (v_u + s), 0.5 * eps * eps / (s - v_u))

        self._structure_fns = ca.Function(
            "structure", [p, lam, u, r] + data_in,
            [H_th, A, B, E, ca.jacobian(ca.gradient(H, v), v), ca.jacobian(H_th, theta)])
        self.speed_unprojected = ca.Function("v_u", [lam, w], [v_u], ["lam", "w"], ["v_u"])
        self.controls = ca.Function("u_star", [lam, w], [v_exact, theta_star],
                                    ["lam", "w"], ["v", "theta"])
        self.controls_smooth = ca.Function("u_star_eps", [lam, w, eps], [v_smooth, theta_star],
                                           ["lam", "w", "eps"], ["v", "theta"])

        z = ca.SX.sym("z", 4)
        names = ["z"] + data_names
        for suffix, v_star, extra, extra_names in (("", v_exact, [], []),
                                                    ("_smooth", v_smooth, [eps], ["eps"])):
            u_star = ca.vertcat(v_star, theta_star)
            rhs = ca.vertcat(prob.dynamics(p, u_star),
                             ca.substitute(lam_dot_u, u, u_star))
            rhs = ca.substitute(rhs, ca.vertcat(p, lam), z)
            args = [z] + data_in + extra
            setattr(self, "rhs" + suffix,
                    ca.Function("rhs" + suffix, args, [rhs], names + extra_names, ["z_dot"]))
            setattr(self, "jac" + suffix,
                    ca.Function("rhs_jac" + suffix, args, [ca.jacobian(rhs, z)],
                                names + extra_names, ["dz_dot_dz"]))

        za, zb = ca.SX.sym("za", 4), ca.SX.sym("zb", 4)
        p0, pT = ca.SX.sym("p0", 2), ca.SX.sym("pT", 2)
        res = ca.vertcat(za[0:2] - p0, prob.terminal(zb[0:2], pT))
        self.bc = ca.Function("bc", [za, zb, p0, pT], [res], ["za", "zb", "p0", "pT"], ["res"])
        self.bc_jac = ca.Function("bc_jac", [za, zb, p0, pT],
                                  [ca.jacobian(res, za), ca.jacobian(res, zb)],
                                  ["za", "zb", "p0", "pT"], ["dres_dza", "dres_dzb"])
        self._maps: dict = {}
        self._verify_structure()
        self.build_time_s = time.perf_counter() - t_build

    def _verify_structure(self, n_points: int = 8) -> None:
        """Check the assumptions behind the closed-form maximiser at random points."""
        rng = np.random.default_rng(12345)
        m = self.n_obstacles
        for _ in range(n_points):
            p = rng.normal(0, 2, 2)
            lam = rng.normal(0, 2, 2)
            u = np.array([rng.uniform(0.1, 1.0), rng.uniform(-np.pi, np.pi)])
            w = np.concatenate([[rng.uniform(0, 1), rng.uniform(0.5, 1.5), rng.uniform(1.2, 2)],
                                rng.uniform(0.2, 1.5, m)])
            u[0] *= w[2]
            P = p[:, None] + rng.normal(0, 3, (2, m))
            d = rng.uniform(0.1, 0.5, m)
            args = [rng.normal(0, 2, 2), P, d, w]
            outs = []
            for rr in (0.5, 1.0, 2.0):
                outs.append([float(np.asarray(o).item()) for o in
                             self._structure_fns(p, lam, u, rr, *args)])
            H_th, A, B, _, H_vv, H_thth = outs[0]
            E = [o[3] for o in outs]
            scale = 1 + abs(A) + abs(B)
            ok = (abs(H_th - u[0] * (A * np.cos(u[1]) + B * np.sin(u[1]))) < 1e-9 * scale
                  and abs((E[1] - E[0]) / 0.5 - (E[2] - E[1]) / 1.0) < 1e-9 * (1 + max(map(abs, E)))
                  and H_vv < 0)
            if not ok:
                raise RuntimeError("the Hamiltonian of PursuitProblem no longer has the structure "
                                   "the closed-form control law assumes (sinusoidal in theta, "
                                   "dH/dv affine in 1/(v_max - v), concave in v)")

    def mapped(self, name: str, n: int) -> ca.Function:
        """``getattr(self, name).map(n)``, cached per mesh size."""
        key = (name, n)
        fn = self._maps.get(key)
        if fn is None:
            if len(self._maps) > 256:
                self._maps.clear()
            fn = self._maps[key] = getattr(self, name).map(n)
        return fn


@lru_cache(maxsize=16)
def _cached_system(n_obstacles: int) -> PMPSystem:
    return PMPSystem(n_obstacles)


def pmp_system(n_obstacles: int) -> tuple[PMPSystem, float]:
    """The built :class:`PMPSystem`, from a cache when one exists.

    Returns
    -------
    system : PMPSystem
    build_time_s : float
        Time spent building for this call: 0 when it came from the cache.
    """
    hits = _cached_system.cache_info().hits
    sysm = _cached_system(int(n_obstacles))
    return sysm, (0.0 if _cached_system.cache_info().hits > hits else sysm.build_time_s)


# ----------------------------------------------------------------------------- numerics

def _reference(data: ProblemData, t: np.ndarray):
    """Target (2, M) and obstacles (2, M*m) columns at times ``t`` (M,)."""
    tar = np.asarray(data.target(t), dtype=float).T
    m = data.n_obstacles
    if m:
        obs = data.obstacle_positions(t).transpose(2, 1, 0).reshape(2, t.size * m)
    else:
        obs = np.zeros((2, 0))
    return tar, obs


@dataclass
class _Problem:
    """One BVP instance: data, built system, weights (with barrier scale) and smoothing."""

    data: ProblemData
    system: PMPSystem
    w: np.ndarray
    eps: float = 0.0          # 0: exact law
    p0: np.ndarray = field(init=False)
    pT: np.ndarray = field(init=False)

    def __post_init__(self):
        self.p0 = np.asarray(self.data.start, float)
        self.pT = self.data.target_end()

    def _call(self, name: str, t: np.ndarray, y: np.ndarray):
        smooth = self.eps > 0
        fn = self.system.mapped(name + ("_smooth" if smooth else ""), t.size)
        tar, obs = _reference(self.data, t)
        args = [y, tar, obs, self.data.margins, self.w] + ([self.eps] if smooth else [])
        return np.asarray(fn(*args))

    def fun(self, t, y):
        return self._call("rhs", t, y)

    def fun_jac(self, t, y):
        J = self._call("jac", t, y)
        return J.reshape(4, t.size, 4).transpose(0, 2, 1)

    def bc(self, ya, yb):
        return np.asarray(self.system.bc(ya, yb, self.p0, self.pT)).ravel()

    def bc_jac(self, ya, yb):
        a, b = self.system.bc_jac(ya, yb, self.p0, self.pT)
        return np.asarray(a), np.asarray(b)

    def controls(self, y: np.ndarray):
        M = y.shape[1]
        if self.eps > 0:
            v, th = self.system.mapped("controls_smooth", M)(y[2:4], self.w, self.eps)
        else:
            v, th = self.system.mapped("controls", M)(y[2:4], self.w)
        return np.asarray(v).ravel(), np.asarray(th).ravel()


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


def seed_from_plan(data: ProblemData, seed: Union[PlanResult, RawSolution], *,
                   max_points: int = 401):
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
        raw = seed.extras.get("raw") if seed.method == "direct" else None
        if isinstance(raw, RawSolution):
            seed = raw
        elif seed.trajectory is None:
            raise ValueError("the seed plan has no trajectory")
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


def _output_grid(mesh: np.ndarray, span: float) -> np.ndarray:
    """The mesh with intervals longer than span / OUTPUT_SAMPLES subdivided evenly."""
    h_max = span / OUTPUT_SAMPLES
    pieces = [mesh[:1]]
    for a, b in zip(mesh[:-1], mesh[1:]):
        k = max(1, int(math.ceil((b - a) / h_max - 1e-9)))
        pieces.append(np.linspace(a, b, k + 1)[1:])
    return np.concatenate(pieces)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)


def _cost_and_margins(prob: _Problem, sol, grid: np.ndarray):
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
    tar, obs = _reference(prob.data, tt)
    sysm, data = prob.system, prob.data
    n = tt.size
    L = np.asarray(sysm.problem.running_cost.map(n)(
        zq[0:2], np.vstack([v, th]), tar, obs, data.margins, data.weights)).ravel()
    J = float(np.dot(wq, L[:tq.size]))
    g_min = np.inf
    if data.n_obstacles:
        g = np.asarray(sysm.problem.margins.map(n)(zq[0:2], obs, data.margins))
        g_min = float(np.min(g))
    return J, g_min


class _Run:
    """solve_bvp attempts of one solve_indirect call: settings, log, last attempt."""

    def __init__(self, tol: float, max_nodes: int):
        self.tol, self.max_nodes = tol, max_nodes
        self.log: list = []
        self.last = None

    def attempt(self, prob: _Problem, t, z, label: str, barrier_scale=None):
        t_call = time.perf_counter()
        res = solve_bvp(prob.fun, prob.bc, t, z, fun_jac=prob.fun_jac, bc_jac=prob.bc_jac,
                        tol=self.tol, max_nodes=self.max_nodes)
        ok = res.status == 0 and bool(np.all(np.isfinite(res.y)))
        self.log.append({"stage": label, "eps": prob.eps, "barrier_scale": barrier_scale,
                         "status": int(res.status), "message": str(res.message),
                         "niter": int(res.niter), "nodes": int(res.x.size), "success": ok,
                         "time_s": time.perf_counter() - t_call})
        self.last = (res, _Problem(prob.data, prob.system, prob.w.copy(), prob.eps))
        return res, ok


def solve_indirect(data: ProblemData, *, seed: Union[PlanResult, RawSolution, None] = None,
                   tol: float = 1e-6, max_nodes: int = 2000, cold: bool = False,
                   continuation: bool = True, exact_first: bool = True,
                   seed_nodes: int = 100) -> PlanResult:
    """Solve the PMP boundary value problem of eq. (9) with ``scipy.integrate.solve_bvp``.

    Parameters
    ----------
    data : ProblemData
    seed : PlanResult or RawSolution, optional
        A direct plan (states and NLP multipliers) or an earlier indirect plan. When None
        and ``cold`` is False, a direct plan with ``seed_nodes`` intervals is computed
        first (:func:`~pursuit_ocp.planner.plan_direct`) and used.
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
    seed_nodes : int
        N of the direct plan computed when no seed is given.

    Returns
    -------
    PlanResult
        ``method='indirect'``; ``trajectory`` on the final mesh, intervals subdivided to at
        most horizon/400 (instantaneous samples, not piecewise constant); ``costates``
        (n, 2) in the paper's convention on the same grid; ``cost`` J integrated densely
        (Gauss-Legendre on the dense solution); ``success`` when ``solve_bvp`` converged
        (status 0) with the exact law and the solution keeps every margin; ``status``
        'converged', or 'max_nodes', 'singular_jacobian', 'bc_tolerance',
        'margin_violated', 'nonfinite'. ``extras``: 'sol' (scipy's result, ``sol.sol`` the
        dense C1 interpolant), 'mesh', 'eps' (0 = exact law), 'stages' (the continuation
        log), 'costate_convention'.
    """
    if not data.t_final > data.t0:
        raise ValueError(f"empty horizon: t0={data.t0} >= t_final={data.t_final}")
    sysm, build_time = pmp_system(data.n_obstacles)
    t_seed = time.perf_counter()
    if cold:
        t, z = straight_line_seed(data)
        seed_kind = "straight line"
    else:
        if seed is None:
            from ..planning.multistart import plan_direct  # local: planner is a heavier import
            seed = plan_direct(data, nodes=seed_nodes)
        t, z = seed_from_plan(data, seed)
        seed_kind = "seed"
    t_start = time.perf_counter()
    seed_time = t_start - t_seed
    w_full = data.weights.astype(float)
    run = _Run(tol, max_nodes)
    exact = _Problem(data, sysm, w_full.copy(), 0.0)
    res, ok, smoothed = None, False, None
    if exact_first or not continuation:
        res, ok = run.attempt(exact, t, z, "exact")
    if not ok and continuation:
        prob = _Problem(data, sysm, w_full.copy(), EPS_START * data.v_max)
        cur, ok_c = run.attempt(prob, t, z, "smooth")
        if not ok_c and data.n_obstacles:
            cur, ok_c = _ramp_barrier(run, prob, t, z, w_full)
        if ok_c:
            cur, ok_c = _ramp_eps(run, prob, cur, EPS_START * data.v_max, EPS_END * data.v_max)
        if ok_c:
            smoothed = (cur, _Problem(data, sysm, w_full.copy(), prob.eps))
            res, ok = run.attempt(exact, cur.x, cur.y, "exact")
    if ok:
        res, prob = res, exact
    elif smoothed is not None:
        res, prob = smoothed
    else:
        res, prob = run.last
    solve_time = time.perf_counter() - t_start
    log = run.log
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

    success = False
    last = log[-1]
    if ok and traj is not None and g_min > 0 and np.isfinite(cost):
        status, success = "converged", True
        message = (f"solve_bvp converged from the {seed_kind} ({len(log)} stage(s), "
                   f"{res.x.size} mesh nodes, max rms residual {np.max(res.rms_residuals):.1e})")
    elif ok and traj is not None:
        status = "margin_violated"
        message = "the BVP solution enters an obstacle margin"
    elif smoothed is not None:
        status = "smoothed_only"
        message = (f"only the smoothed law (eps = {prob.eps:.2g} m/s) converged; the exact "
                   f"law failed from it: {last['message']}")
    elif traj is None:
        status = "nonfinite"
        message = f"solve_bvp produced non-finite values from the {seed_kind}"
    else:
        status = (_BVP_STATUS.get(res.status, f"status_{res.status}") if res.status != 0
                  else "continuation_incomplete")
        message = (f"solve_bvp did not converge from the {seed_kind}: {last['message']} "
                   f"(last stage {last['stage']}, eps = {last['eps']:.2g}, "
                   f"barrier scale {last['barrier_scale'] or 1:.2g})")
    stats = SolverStats(name="solve_bvp", status=status, iterations=iterations,
                        solve_time_s=solve_time, build_time_s=build_time)
    return PlanResult(
        success=success, status=status, message=message, method="indirect",
        trajectory=traj, cost=cost, stats=stats, costates=costates,
        extras={"sol": res, "mesh": res.x, "eps": prob.eps, "stages": log,
                "seed_time_s": seed_time,
                "costate_convention": "paper (maximum principle): heading = atan2(lam2, lam1), "
                                      "lam = -(multiplier of PursuitProblem.hamiltonian)"})


def _ramp_barrier(run: _Run, prob: _Problem, t, z, w_full, max_stages: int = 20):
    """Raise the obstacle weights from BARRIER_START * w_b to w_b (adaptive steps)."""
    m = prob.data.n_obstacles

    def solve_at(scale, t, z):
        prob.w = w_full.copy()
        prob.w[3:3 + m] *= scale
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


def _ramp_eps(run: _Run, prob: _Problem, cur, eps0, eps1, max_stages: int = 20):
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


# ----------------------------------------------------------------------------- cross-check

def _positions(plan: PlanResult, t: np.ndarray) -> np.ndarray:
    sol = plan.extras.get("sol") if plan.method == "indirect" else None
    if sol is not None and getattr(sol, "sol", None) is not None and np.all(np.isfinite(sol.y)):
        return sol.sol(t)[0:2].T
    s = plan.sample(t)
    return np.column_stack([s["x"], s["y"]])


def cross_check(direct: PlanResult, indirect: PlanResult, *, n_dense: int = 4001) -> dict:
    """The contract's ``cross_check`` object comparing a direct and an indirect plan.

    ``max_position_diff`` (m): max of ``|p_direct(t) - p_indirect(t)|`` over the union of
    both grids and ``n_dense`` uniform times; the direct plan is read as its exact
    straight segments, the indirect one through the solver's dense interpolant.
    ``cost_rel_diff``: ``|J_direct - J_indirect| / max(|J_indirect|, 1e-12)``, each J as
    its method evaluates it (direct: midpoint rule on its grid; indirect: dense
    quadrature of the BVP solution). Both are None when either plan has no trajectory.
    ``indirect`` holds the indirect solution on its own grid as plain lists (costates in
    the paper's convention), or None.
    """
    out = {"indirect_status": indirect.status, "max_position_diff": None,
           "cost_rel_diff": None, "indirect": None}
    tr_i = indirect.trajectory
    if tr_i is not None:
        lam = (np.asarray(indirect.costates) if indirect.costates is not None
               else np.full((tr_i.t.size, 2), np.nan))
        out["indirect"] = {
            "t": tr_i.t.tolist(), "x": tr_i.x.tolist(), "y": tr_i.y.tolist(),
            "v": tr_i.v.tolist(), "theta": tr_i.theta.tolist(),
            "lambda1": lam[:, 0].tolist(), "lambda2": lam[:, 1].tolist(),
            "cost": float(indirect.cost)}
    if tr_i is not None and direct.trajectory is not None:
        tr_d = direct.trajectory
        lo, hi = max(tr_d.t[0], tr_i.t[0]), min(tr_d.t[-1], tr_i.t[-1])
        t = np.union1d(np.linspace(lo, hi, n_dense),
                       np.concatenate([tr_d.t, tr_i.t]))
        t = t[(t >= lo) & (t <= hi)]
        diff = _positions(direct, t) - _positions(indirect, t)
        out["max_position_diff"] = float(np.max(np.hypot(diff[:, 0], diff[:, 1])))
        if np.isfinite(direct.cost) and np.isfinite(indirect.cost):
            out["cost_rel_diff"] = float(abs(direct.cost - indirect.cost)
                                         / max(abs(indirect.cost), 1e-12))
    return out


def certify(data: ProblemData, plan: PlanResult, *, refine: int = 4) -> dict:
    """Cross-check a direct plan against the indirect method, at two resolutions.

    The plan is re-solved at ``refine`` times its N, warm-started from itself
    (so the same local optimum), and the indirect solution is seeded from that
    finer plan. The contract's ``max_position_diff`` and ``cost_rel_diff``
    compare the two *methods* (fine direct vs indirect); ``plan_max_position_diff``
    and ``plan_cost_rel_diff`` compare the reported N-interval plan itself with
    the indirect solution, i.e. its discretisation error.

    Parameters
    ----------
    data : ProblemData
    plan : PlanResult
        A successful direct plan.
    refine : int
        Resolution factor of the fine direct solve.

    Returns
    -------
    dict
        :func:`cross_check`'s fields plus ``direct_nodes``,
        ``plan_max_position_diff`` and ``plan_cost_rel_diff``.
    """
    from ..planning.initial import guess_from_path
    from ..planning.multistart import plan_direct

    nodes = refine * (plan.trajectory.t.size - 1)
    t = np.linspace(data.t0, data.t_final, nodes + 1)
    s = plan.trajectory.sample(t)
    guess = guess_from_path(np.vstack([s["x"], s["y"]]), (data.t_final - data.t0) / nodes,
                            "refine")
    fine = plan_direct(data, nodes=nodes, initial_guesses=(guess,))
    reference = fine if fine.success else plan
    indirect = solve_indirect(data, seed=reference)
    out = cross_check(reference, indirect)
    at_plan = cross_check(plan, indirect)
    out.update(direct_nodes=int(reference.trajectory.t.size - 1),
               plan_max_position_diff=at_plan["max_position_diff"],
               plan_cost_rel_diff=at_plan["cost_rel_diff"])
    return out
