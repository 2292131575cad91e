"""The condensed transcription as CasADi functions, evaluated in place.

The problem of :mod:`pursuit_ocp.solvers.newton`: the direct transcription
condensed to the interior nodes ``P = (p_1, ..., p_N-1)`` (controls are the
segments between nodes). :class:`CondensedFunctions` builds, for m obstacles and N
intervals, three functions of ``(P, par)``:

* ``newton_fgh`` -> ``(J, domain, dJ/dP, lower triangle of d2J/dP2)``,
* ``newton_f`` -> ``(J, domain)``, for the line search,
* ``newton_solution`` -> the lifted margins and the KKT multipliers of the dynamics,

where ``domain`` is positive iff every simple bound of the lifted NLP holds strictly.
They read and write fixed NumPy buffers through CasADi's buffer API (a plain call
converts every argument, ~150 us here; this is ~20-70 us), and switch to compiled
code (:mod:`pursuit_ocp.solvers.jit`) when it is there.
"""

from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np
from scipy.linalg.lapack import dpbtrf

from . import jit
from .base import SIGMA_MAX
from .work import Evaluations, counted, prices
from ..model.problem import ProblemData, PursuitProblem

__all__ = ["CondensedFunctions", "band_width", "cache_key", "shifted_cholesky"]


@dataclass(frozen=True)
class _Path:
    """The symbolic path through the free nodes and the parameters it depends on."""

    problem: PursuitProblem
    par: ca.SX
    free: ca.SX
    h: ca.SX
    w: ca.SX
    ref: ca.SX
    X: ca.SX
    step: ca.SX
    speed: ca.SX
    mid: ca.SX
    g_mid: ca.SX
    margins: Callable
    turn: ca.SX | None


def _path(
    m: int, N: int, margin_slots: slice, moving_slots: slice, n_par: int, turn: slice | None
) -> _Path:
    prob = PursuitProblem(m)
    n_ref = 2 * (1 + m) * (2 * N + 1)
    par = ca.SX.sym("par", n_par)
    p0, p_end, h = par[0:2], par[2:4], par[4]
    w = par[5 : 8 + m]
    d = par[margin_slots]
    ref = ca.reshape(par[8 + 2 * m : 8 + 2 * m + n_ref], 2 * (1 + m), 2 * N + 1)
    moving = par[moving_slots].T
    free = ca.SX.sym("P", 2 * (N - 1))
    X = ca.horzcat(p0, ca.reshape(free, 2, N - 1), p_end)
    step = X[:, 1:] - X[:, :-1]
    # A standing interval has length 0 exactly: its speed is 0 with derivatives
    # 0 (not the 0/0 of |d| at d = 0).
    speed = ca.sqrt(ca.sum1(step * step) + (1 - moving)) * moving / h
    mid = 0.5 * (X[:, :-1] + X[:, 1:])

    def margins(P, cols):  # g (m, n) at positions P (2, n), obstacles at ref columns
        return prob.margins_along(P, ref[2:, cols], d)

    g_mid = margins(mid, slice(1, 2 * N, 2)) if m else ca.SX(0, N)
    return _Path(
        problem=prob,
        par=par,
        free=free,
        h=h,
        w=w,
        ref=ref,
        X=X,
        step=step,
        speed=speed,
        mid=mid,
        g_mid=g_mid,
        margins=margins,
        turn=None if turn is None else par[turn],
    )


def _cost_functions(path: _Path, m: int, N: int, eps: float, opts: dict, hard_margins: bool = True):
    """``newton_fgh``, ``newton_f`` and the band indices of the Hessian's nonzeros."""
    prob, ref, w, free, par, speed = (
        path.problem,
        path.ref,
        path.w,
        path.free,
        path.par,
        path.speed,
    )
    g_node = path.margins(path.X[:, 1:], slice(2, 2 * N + 1, 2)) if m else ca.SX(0, N)
    controls = ca.vertcat(speed, ca.SX.zeros(1, N))  # heading does not enter the cost
    cost = path.h * ca.sum2(
        prob.stage_cost_lifted.map(N)(
            path.mid, controls, ref[0:2, 1::2], path.g_mid, ca.repmat(w, 1, N)
        )
    )
    if path.turn is not None:  # couples three consecutive nodes: a band of half-width 5
        cost += prob.turn_cost(path.step / path.h, path.turn, path.h)
    # The domain: positive iff every simple bound of the lifted NLP holds strictly.
    # Barrier-only (the paper's formulation): the nodes' margins are no bounds.
    room = ca.vertcat(
        ca.vec(SIGMA_MAX * w[2] - speed),
        ca.vec(path.g_mid - eps),
        ca.vec(g_node - eps) if hard_margins else ca.SX(0, 1),
    )
    domain = ca.mmin(room)
    hess, grad = ca.hessian(cost, free)
    lower = ca.tril(hess)
    sp = lower.sparsity()
    rows, cols = np.array(sp.row()), np.array(sp.get_col())
    if np.any(rows - cols > band_width(path.turn is not None)):
        raise AssertionError("Hessian is wider than its band")  # a modelling slip
    n = 2 * (N - 1)
    # Flat indices into LAPACK's lower band storage ab[i - j, j] = H[i, j].
    band_index = (rows - cols) * n + cols
    # (CasADi's stubs leave SXElem, what SX.nonzeros() gives, out of vertcat's arguments.)
    fgh = ca.Function(
        "newton_fgh",
        [free, par],
        [ca.vertcat(cost, domain, grad, ca.vertcat(*lower.nonzeros()))],  # type: ignore[call-overload]
        opts,
    )
    f = ca.Function("newton_f", [free, par], [ca.vertcat(cost, domain)], opts)
    return fgh, f, band_index


def _solution_function(path: _Path, m: int, N: int, opts: dict) -> ca.Function:
    """``newton_solution``: the lifted margins, the dynamics' multipliers and dl/dmid."""
    prob, ref, w, h, mid, speed = path.problem, path.ref, path.w, path.h, path.mid, path.speed
    # KKT multipliers of the dynamics p_k+1 - p_k - h f(u_k) = 0 of the lifted
    # NLP (CasADi's sign, L = J + lam^T g): stationarity in (v_k, theta_k) gives
    # lam_k = dl_k/dv e_theta + (h/2) grad_mid l_k, l_k the integrand of interval k.
    mid_s, speed_s = ca.SX.sym("mid", 2, N), ca.SX.sym("v", 1, N)
    integrand = ca.sum2(
        prob.stage_cost_lifted.map(N)(
            mid_s,
            ca.vertcat(speed_s, ca.SX.zeros(1, N)),
            ref[0:2, 1::2],
            path.margins(mid_s, slice(1, 2 * N, 2)) if m else ca.SX(0, N),
            ca.repmat(w, 1, N),
        )
    )
    dl_dmid = ca.reshape(ca.gradient(integrand, ca.vec(mid_s)), 2, N)
    dl_dv = ca.reshape(ca.gradient(integrand, ca.vec(speed_s)), 1, N)
    heading = path.step / ca.repmat(ca.fmax(speed * h, 1e-300), 2, 1)
    lam = ca.repmat(dl_dv, 2, 1) * heading + 0.5 * h * dl_dmid
    if path.turn is not None:  # the turn term depends on the controls u_k = step_k / h
        u = ca.SX.sym("u", 2, N)
        turn = prob.turn_cost(u, path.turn, h)
        dturn = ca.substitute(ca.reshape(ca.gradient(turn, ca.vec(u)), 2, N), u, path.step / h)
        lam += dturn / h
    lam = ca.substitute(
        lam, ca.vertcat(ca.vec(mid_s), ca.vec(speed_s)), ca.vertcat(ca.vec(mid), ca.vec(speed))
    )
    dl_dmid = ca.substitute(
        dl_dmid, ca.vertcat(ca.vec(mid_s), ca.vec(speed_s)), ca.vertcat(ca.vec(mid), ca.vec(speed))
    )
    return ca.Function(
        "newton_solution",
        [path.free, path.par],
        [ca.vertcat(ca.vec(path.g_mid), ca.vec(lam), ca.vec(dl_dmid))],
        opts,
    )


class CondensedFunctions:
    """The built functions of the condensed problem and the buffers they work in.

    Parameters
    ----------
    n_obstacles, nodes : int
        m and N >= 2.
    safety_epsilon : float
        ε of the margin bounds, m^2.
    hard_margins : bool, optional
        False (``solver.margin_constraints: barrier-only``): the nodes' margins are no
        bounds of the domain; the midpoints' barriers stay.
    turn : bool, optional
        With the turn term (:meth:`~pursuit_ocp.model.problem.PursuitProblem.turn_cost`):
        the Hessian is block pentadiagonal (half-width 5) instead of tridiagonal.

    Attributes
    ----------
    par : ndarray, shape (8 + 2m + 2(1+m)(2N+1) + N (+ 6),)
        The instance, one vector (:meth:`parameters`): p0 (2) m, p_N (2) m, h s,
        w (3+m: w_d, w_v, v_max m/s, w_b), d (m) m, the reference (column-major, m),
        which intervals move (1) or stand still (0, the active set), and with ``turn``
        the turn parameters (:meth:`~pursuit_ocp.model.problem.ProblemData.turn_parameters`).
    x, trial : ndarray, shape (2(N-1),)
        Interior nodes (m, column-major) read by :meth:`eval_fgh` / :meth:`eval_solution`
        and by :meth:`eval_f`.
    out : ndarray
        ``(J, domain, dJ/dP (2(N-1),), Hessian lower-band nonzeros)`` of :meth:`eval_fgh`.
    out_f : ndarray, shape (2,)
        ``(J, domain)`` of :meth:`eval_f`.
    out_solution : ndarray, shape ((m + 4) N,)
        Lifted margins (m, N) m^2, multipliers (2, N) and dl/dmid (2, N), column-major.
    band : ndarray, shape (4, 2(N-1)), or (6, 2(N-1)) with ``turn``
        Work array of LAPACK's lower band storage of the Hessian.
    band_index : ndarray of int
        Flat indices into ``band`` of the Hessian's nonzeros in ``out``.
    n_free : int
        2(N-1), the number of free variables.
    margin_slots, moving_slots : slice
        Where d and the moving flags sit in ``par``.
    v_max_slot : int
        Where v_max sits in ``par``.
    turn, hard_margins : bool
        The parameters of the same name.
    compiled : bool
        Whether compiled functions are in use.
    lock : threading.Lock
        Held while the buffers are in use and while compiled functions are adopted.
    evaluations : Evaluations
        What the evaluators and factorisations did since the last reset (a solve's work),
        its evaluations priced by these functions' size (:func:`~pursuit_ocp.solvers.work.prices`).
    """

    def __init__(
        self,
        n_obstacles: int,
        nodes: int,
        safety_epsilon: float,
        hard_margins: bool = True,
        turn: bool = False,
    ):
        m, N = n_obstacles, nodes
        n_ref = 2 * (1 + m) * (2 * N + 1)
        self.margin_slots = slice(8 + m, 8 + 2 * m)
        self.v_max_slot = 7
        self.moving_slots = slice(8 + 2 * m + n_ref, 8 + 2 * m + n_ref + N)
        n_par = 8 + 2 * m + n_ref + N
        self.turn, self.hard_margins = turn, hard_margins
        turn_slots = slice(n_par, n_par + 6) if turn else None
        n_par += 6 if turn else 0
        path = _path(m, N, self.margin_slots, self.moving_slots, n_par, turn_slots)
        opts = {"cse": turn}  # the turn term's Hessian has many common subexpressions
        self._fgh, self._f, self.band_index = _cost_functions(
            path, m, N, safety_epsilon, opts, hard_margins
        )
        # Evaluated once a solve and not priced: no CSE, which would cost ~100 ms a build.
        self._solution = _solution_function(path, m, N, {})
        n = self.n_free = 2 * (N - 1)
        self.x, self.trial = np.zeros(n), np.zeros(n)
        self.par = np.zeros(n_par)
        self.out = np.zeros(self._fgh.nnz_out(0))
        self.out_f = np.zeros(2)
        self.band = np.zeros((band_width(turn) + 1, n))
        self.out_solution = np.zeros((m + 4) * N)
        self.lock = threading.Lock()
        fgh_price, f_price = prices(self._fgh.n_instructions(), self._f.n_instructions())
        self.evaluations = Evaluations(fgh_price=fgh_price, f_price=f_price)
        self._use(self.functions)
        self.compiled = False
        self.key = cache_key(m, N, safety_epsilon, hard_margins, turn)
        ready = jit.load(self.functions, self.key)
        if ready:
            self._adopt(ready)

    @property
    def functions(self) -> tuple:
        """The CasADi functions ``(newton_fgh, newton_f, newton_solution)``."""
        return (self._fgh, self._f, self._solution)

    def _use(self, functions) -> None:
        """Bind the evaluators to ``(fgh, f, solution)`` (virtual machine or compiled)."""
        fgh, f, solution = functions
        self.eval_fgh = counted(_bind(fgh, (self.x, self.par), self.out), self.evaluations, "fgh")
        self.eval_f = counted(_bind(f, (self.trial, self.par), self.out_f), self.evaluations, "f")
        self.eval_solution = _bind(solution, (self.x, self.par), self.out_solution)

    def _adopt(self, compiled: dict) -> None:
        with self.lock:
            self._use(tuple(compiled[f.name()] for f in self.functions))
            self.compiled = True

    def compile(self, *, wait: bool = True) -> bool:
        """Switch to compiled functions, building them if needed (see
        :meth:`~pursuit_ocp.solvers.newton.CondensedNewton.compile`)."""
        if not self.compiled:
            ready = jit.compiled(
                self.functions, self.key, wait=wait, on_ready=None if wait else self._adopt
            )
            if ready:
                self._adopt(ready)
        return self.compiled

    def parameters(self, data: ProblemData, ref: np.ndarray) -> np.ndarray:
        """The :attr:`par` vector of an instance, every interval moving.

        Parameters
        ----------
        data : ProblemData
        ref : ndarray, shape (2(1+m), 2N+1)
            The reference (:func:`~pursuit_ocp.solvers.base.reference_samples`), m.
        """
        N = self.moving_slots.stop - self.moving_slots.start
        h = (data.t_final - data.t0) / N
        return np.concatenate(
            [
                data.start,
                ref[0:2, -1],
                [h],
                data.weights,
                data.margins,
                ref.ravel(order="F"),
                np.ones(N),
                data.turn_parameters() if self.turn else [],
            ]
        )


def band_width(turn: bool) -> int:
    """The Hessian's lower band half-width: 3 (interval k couples nodes k and k+1, 2x2
    blocks), 5 with the turn term (consecutive intervals couple three nodes)."""
    return 5 if turn else 3


def cache_key(
    n_obstacles: int,
    nodes: int,
    safety_epsilon: float,
    hard_margins: bool = True,
    turn: bool = False,
) -> str:
    """The name of the compiled functions of one (m, N, ε, margin mode, turn term) in the
    compiled cache
    (:mod:`pursuit_ocp.solvers.jit`): a digest of everything they depend on (this
    module, the model, the platform)."""
    digest = hashlib.sha256()
    package = Path(__file__).resolve().parent.parent
    for path in (package / "model" / "problem.py", Path(__file__).resolve()):
        digest.update(path.read_bytes())
    key = (jit.platform_tag(), n_obstacles, nodes, float(safety_epsilon))
    modes = (() if hard_margins else ("barrier-only",)) + (("turn",) if turn else ())
    digest.update(repr((*key, *modes)).encode())
    return f"newton-m{n_obstacles}-N{nodes}-{digest.hexdigest()[:20]}"


def _bind(fn: ca.Function, args: tuple, result: np.ndarray):
    """``fn`` evaluated in place on ``args`` into ``result`` (CasADi's buffer API)."""
    buffer, evaluate = fn.buffer()
    for i, a in enumerate(args):
        buffer.set_arg(i, memoryview(a))  # type: ignore[call-arg]  # size: see below
    # CasADi's stub lists a size the SWIG wrapper takes from the buffer itself; numpy's stubs
    # declare ndarray's buffer protocol only for Python >= 3.12 (the config checks 3.10).
    buffer.set_res(0, memoryview(result))  # type: ignore[call-arg, arg-type]
    evaluate.buffer = buffer  # keep the buffer alive with its trigger
    return evaluate


def shifted_cholesky(band: np.ndarray, shift: float, counts: Evaluations | None = None):
    """Cholesky factor of a symmetric band matrix, shifted until it is positive definite.

    Parameters
    ----------
    band : ndarray, shape (b + 1, n)
        LAPACK's lower band storage of H (half-width b); left unchanged.
    shift : float
        The Levenberg shift of the previous factorisation (0 if none).
    counts : Evaluations, optional
        Counts each factorisation tried.

    Returns
    -------
    factor : ndarray or None
        The factor of ``H + shift I`` (for ``dpbtrs``); None when no shift up to
        1e12 times H's mean diagonal makes it positive definite.
    shift : float
        0 when H itself is positive definite, else the shift used: from a tenth of
        the last one (at least 1e-6 of the mean diagonal), growing tenfold.
    """
    factor, info = dpbtrf(band, lower=1)
    if counts is not None:
        counts.factorizations += 1
    if info == 0:
        return factor, 0.0
    # Indefinite: a Levenberg shift, from a tenth of the last one.
    scale = max(float(np.abs(band[0]).sum()) / band.shape[1], 1e-12)  # the mean, sans dispatch
    shift = max(0.1 * shift, 1e-6 * scale)
    while info != 0:
        if shift > 1e12 * scale:
            return None, shift
        band[0] += shift
        factor, info = dpbtrf(band, lower=1)
        if counts is not None:
            counts.factorizations += 1
        band[0] -= shift
        if info != 0:
            shift *= 10.0
    return factor, shift
