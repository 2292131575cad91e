"""Indirect method, the model part: Pontryagin's optimality system as CasADi functions.

:class:`PMPSystem` derives the system symbolically; :class:`BvpInstance` evaluates it
on meshes for one :class:`~pursuit_ocp.model.problem.ProblemData`, as the callbacks of
``solve_bvp``. The boundary value problem is solved in :mod:`pursuit_ocp.solvers.bvp`.

Everything is derived symbolically from :class:`~pursuit_ocp.model.problem.PursuitProblem`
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
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .base import cached_build
from ..model.problem import ProblemData, PursuitProblem

__all__ = ["PMPSystem", "pmp_system", "BvpInstance", "mesh_reference"]


@dataclass(frozen=True)
class _Symbols:
    """The CasADi symbols :class:`PMPSystem` builds its expressions in (one time point).

    ``p``, ``lam``, ``u = (v, theta)`` (2,) each; the data columns ``p_tar`` (2,),
    ``P_obs`` (2, m), ``d`` (m,), ``w = (w_d, w_v, v_max, w_b_1..m)``; the smoothing
    ``eps`` and ``r = 1/(v_max - v)`` of the speed law.
    """

    p: ca.SX
    lam: ca.SX
    u: ca.SX
    p_tar: ca.SX
    P_obs: ca.SX
    d: ca.SX
    w: ca.SX
    eps: ca.SX
    r: ca.SX

    @classmethod
    def create(cls, m: int) -> _Symbols:
        """Fresh symbols for ``m`` obstacles."""
        p = ca.SX.sym("p", 2)
        lam = ca.SX.sym("lam", 2)
        u = ca.SX.sym("u", 2)
        p_tar = ca.SX.sym("p_tar", 2)
        P_obs = ca.SX.sym("P_obs", 2, m)
        d = ca.SX.sym("d", m)
        w = ca.SX.sym("w", 3 + m)
        eps = ca.SX.sym("eps")
        r = ca.SX.sym("r")
        return cls(p, lam, u, p_tar, P_obs, d, w, eps, r)

    @property
    def data_in(self) -> list:
        """The data inputs of the functions, in order."""
        return [self.p_tar, self.P_obs, self.d, self.w]

    @property
    def data_names(self) -> list[str]:
        """Their names."""
        return ["p_tar", "P_obs", "d", "w"]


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
        self.problem = PursuitProblem(m)
        sym = _Symbols.create(m)
        H, lam_dot_u = self._build_hamiltonian(sym)
        theta_star, v_exact, v_smooth = self._build_control_law(sym, H)
        self._build_augmented_system(sym, lam_dot_u, theta_star, v_exact, v_smooth)
        self._build_boundary_conditions()
        self._maps: dict = {}
        self._verify_structure()
        self.build_time_s = time.perf_counter() - t_build

    def _build_hamiltonian(self, sym: _Symbols) -> tuple[ca.SX, ca.SX]:
        """The paper's Hamiltonian from the project's minimum-principle one, and lam' at u.

        Sets :attr:`hamiltonian` and :attr:`costate_rhs`; returns ``H_pmp`` and
        ``lam' = -dH_pmp/dp`` as expressions in the symbols.
        """
        p, lam, u = sym.p, sym.lam, sym.u
        data_in, data_names = sym.data_in, sym.data_names
        H = -self.problem.hamiltonian(p, -lam, u, *data_in)
        self.hamiltonian = ca.Function(
            "H_pmp", [p, lam, u] + data_in, [H], ["p", "lam", "u"] + data_names, ["H"]
        )
        lam_dot_u = -ca.gradient(H, p)
        self.costate_rhs = ca.Function(
            "lam_dot",
            [p, lam, u] + data_in,
            [lam_dot_u],
            ["p", "lam", "u"] + data_names,
            ["lam_dot"],
        )
        return H, lam_dot_u

    def _build_control_law(self, sym: _Symbols, H: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        """The maximiser of ``H`` (see the module docstring), exact and smoothed.

        Sets :attr:`speed_unprojected`, :attr:`controls`, :attr:`controls_smooth`
        and the structure checks :meth:`_verify_structure` evaluates; returns
        ``theta*``, ``v* = max(0, v_u)`` and its smooth version (in ``sym.eps``).
        """
        p, lam, u, r, eps, w = sym.p, sym.lam, sym.u, sym.r, sym.eps, sym.w
        v, theta = u[0], u[1]
        v_max = w[2]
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
        v_u = v_max + beta / alpha  # root of alpha + beta / (v_max - v) = 0
        v_exact = ca.fmax(0, v_u)
        # Smooth max (v_u + sqrt(v_u^2 + eps^2)) / 2, without cancellation for v_u << 0.
        s = ca.sqrt(v_u * v_u + eps * eps)
        v_smooth = ca.if_else(v_u >= 0, 0.5 * (v_u + s), 0.5 * eps * eps / (s - v_u))

        self._structure_fns = ca.Function(
            "structure",
            [p, lam, u, r] + sym.data_in,
            [H_th, A, B, E, ca.jacobian(ca.gradient(H, v), v), ca.jacobian(H_th, theta)],
        )
        self.speed_unprojected = ca.Function("v_u", [lam, w], [v_u], ["lam", "w"], ["v_u"])
        self.controls = ca.Function(
            "u_star", [lam, w], [v_exact, theta_star], ["lam", "w"], ["v", "theta"]
        )
        self.controls_smooth = ca.Function(
            "u_star_eps", [lam, w, eps], [v_smooth, theta_star], ["lam", "w", "eps"], ["v", "theta"]
        )
        return theta_star, v_exact, v_smooth

    def _build_augmented_system(
        self,
        sym: _Symbols,
        lam_dot_u: ca.SX,
        theta_star: ca.SX,
        v_exact: ca.SX,
        v_smooth: ca.SX,
    ) -> None:
        """Sets :attr:`rhs`, :attr:`jac` and their ``_smooth`` versions: ``z' (z)`` at ``u*``."""
        p, lam, u, eps = sym.p, sym.lam, sym.u, sym.eps
        data_in, data_names = sym.data_in, sym.data_names
        z = ca.SX.sym("z", 4)
        names = ["z"] + data_names
        for suffix, v_star, extra, extra_names in (
            ("", v_exact, [], []),
            ("_smooth", v_smooth, [eps], ["eps"]),
        ):
            u_star = ca.vertcat(v_star, theta_star)
            rhs = ca.vertcat(self.problem.dynamics(p, u_star), ca.substitute(lam_dot_u, u, u_star))
            rhs = ca.substitute(rhs, ca.vertcat(p, lam), z)
            args = [z] + data_in + extra
            setattr(
                self,
                "rhs" + suffix,
                ca.Function("rhs" + suffix, args, [rhs], names + extra_names, ["z_dot"]),
            )
            setattr(
                self,
                "jac" + suffix,
                ca.Function(
                    "rhs_jac" + suffix,
                    args,
                    [ca.jacobian(rhs, z)],
                    names + extra_names,
                    ["dz_dot_dz"],
                ),
            )

    def _build_boundary_conditions(self) -> None:
        """Sets :attr:`bc` and :attr:`bc_jac`: start and interception, eq. (2)."""
        za, zb = ca.SX.sym("za", 4), ca.SX.sym("zb", 4)
        p0, pT = ca.SX.sym("p0", 2), ca.SX.sym("pT", 2)
        res = ca.vertcat(za[0:2] - p0, self.problem.terminal(zb[0:2], pT))
        self.bc = ca.Function("bc", [za, zb, p0, pT], [res], ["za", "zb", "p0", "pT"], ["res"])
        self.bc_jac = ca.Function(
            "bc_jac",
            [za, zb, p0, pT],
            [ca.jacobian(res, za), ca.jacobian(res, zb)],
            ["za", "zb", "p0", "pT"],
            ["dres_dza", "dres_dzb"],
        )

    def _verify_structure(self, n_points: int = 8) -> None:
        """Check the assumptions behind the closed-form maximiser at random points."""
        rng = np.random.default_rng(12345)
        m = self.n_obstacles
        for _ in range(n_points):
            p = rng.normal(0, 2, 2)
            lam = rng.normal(0, 2, 2)
            u = np.array([rng.uniform(0.1, 1.0), rng.uniform(-np.pi, np.pi)])
            w = np.concatenate(
                [
                    [rng.uniform(0, 1), rng.uniform(0.5, 1.5), rng.uniform(1.2, 2)],
                    rng.uniform(0.2, 1.5, m),
                ]
            )
            u[0] *= w[2]
            P = p[:, None] + rng.normal(0, 3, (2, m))
            d = rng.uniform(0.1, 0.5, m)
            args = [rng.normal(0, 2, 2), P, d, w]
            outs = []
            for rr in (0.5, 1.0, 2.0):
                outs.append(
                    [float(np.asarray(o).item()) for o in self._structure_fns(p, lam, u, rr, *args)]
                )
            H_th, A, B, _, H_vv, H_thth = outs[0]
            E = [o[3] for o in outs]
            scale = 1 + abs(A) + abs(B)
            ok = (
                abs(H_th - u[0] * (A * np.cos(u[1]) + B * np.sin(u[1]))) < 1e-9 * scale
                and abs((E[1] - E[0]) / 0.5 - (E[2] - E[1]) / 1.0) < 1e-9 * (1 + max(map(abs, E)))
                and H_vv < 0
            )
            if not ok:
                raise RuntimeError(
                    "the Hamiltonian of PursuitProblem no longer has the structure "
                    "the closed-form control law assumes (sinusoidal in theta, "
                    "dH/dv affine in 1/(v_max - v), concave in v)"
                )

    def mapped(self, name: str, n: int) -> ca.Function:
        """``getattr(self, name).map(n)``, cached per mesh size."""
        key = (name, n)
        fn = self._maps.get(key)
        if fn is None:
            if len(self._maps) > 256:
                self._maps.clear()
            fn = self._maps[key] = getattr(self, name).map(n)
        return fn


@cached_build(maxsize=16)
def _build(n_obstacles: int) -> PMPSystem:
    return PMPSystem(n_obstacles)


def pmp_system(n_obstacles: int) -> tuple[PMPSystem, float]:
    """The built :class:`PMPSystem`, from a cache when one exists.

    Returns
    -------
    system : PMPSystem
    build_time_s : float
        Time spent building for this call: 0 when it came from the cache.
    """
    return _build(int(n_obstacles))


def mesh_reference(data: ProblemData, t: np.ndarray):
    """Target (2, M) and obstacles (2, M*m) columns at times ``t`` (M,), m: the data
    columns of the mapped :class:`PMPSystem` functions."""
    tar = np.asarray(data.target(t), dtype=float).T
    m = data.n_obstacles
    if m:
        obs = data.obstacle_positions(t).transpose(2, 1, 0).reshape(2, t.size * m)
    else:
        obs = np.zeros((2, 0))
    return tar, obs


@dataclass
class BvpInstance:
    """One BVP instance: data, built system, weights (with barrier scale) and smoothing.

    Its methods are the callbacks ``solve_bvp`` takes (``fun``, ``bc`` and their
    Jacobians, on a mesh ``t`` (M,) s and states ``y`` (4, M)) and the control law
    ``controls(y) -> (v (M,) m/s, theta (M,) rad)``.

    Attributes
    ----------
    data : ProblemData
    system : PMPSystem
        The built optimality system (:func:`~pursuit_ocp.solvers.pmp.pmp_system`).
    w : ndarray, shape (3 + m,)
        ``(w_d, w_v, v_max, w_b_1..m)`` in force (the barrier continuation scales w_b).
    eps : float
        Smoothing of the speed law, m/s; 0 is the exact law.
    p0, pT : ndarray, shape (2,)
        Start and the target's end position, m (from ``data``).
    """

    data: ProblemData
    system: PMPSystem
    w: np.ndarray
    eps: float = 0.0  # 0: exact law
    p0: np.ndarray = field(init=False)
    pT: np.ndarray = field(init=False)

    def __post_init__(self):
        self.p0 = np.asarray(self.data.start, float)
        self.pT = self.data.target_end()

    def _call(self, name: str, t: np.ndarray, y: np.ndarray):
        smooth = self.eps > 0
        fn = self.system.mapped(name + ("_smooth" if smooth else ""), t.size)
        tar, obs = mesh_reference(self.data, t)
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
