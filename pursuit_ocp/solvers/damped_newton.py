"""The damped Newton iteration of the condensed solver, on its buffers.

One Newton step is a banded Cholesky factorisation of the Hessian in the interior
nodes (repaired by a Levenberg shift, :func:`~pursuit_ocp.solvers.condensed.shifted_cholesky`),
damped by an Armijo backtracking that never leaves the domain. The functions work in
place in the buffers of a :class:`~pursuit_ocp.solvers.condensed.CondensedFunctions`
(``fns.par`` holds the instance, the standing set included); the solver built on it is
:class:`~pursuit_ocp.solvers.newton.CondensedNewton`.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbtrs

from .active_set import STANDSTILL
from .condensed import CondensedFunctions, shifted_cholesky
from .node_margins import NodeMargins
from .standstill import Grouping

__all__ = [
    "damped_newton",
    "backtrack",
    "slowest_speed",
    "ARMIJO",
    "MIN_STEP",
    "ROUNDING",
    "PINNED",
]

#: Armijo sufficient-decrease constant and the smallest step tried.
ARMIJO = 1e-4
MIN_STEP = 1e-12
#: Relative size of the rounding error of J (N terms of order |J|/N, summed).
ROUNDING = 1e-13
#: Room to the domain's edge, as a fraction of the starting room, below which damped
#: steps mean a bound without a barrier is being pressed.
PINNED = 1e-3


def damped_newton(
    fns: CondensedFunctions,
    groups: Grouping | None,
    P: np.ndarray,
    tolerance: float,
    max_iter: int,
    v_max: float,
    margins: NodeMargins | None = None,
) -> tuple[np.ndarray, str, bool, int]:
    """Damped Newton from interior nodes ``P`` (2(N-1),) m; ``fns.par`` holds the instance.

    ``groups`` merges the nodes of the standing intervals (None: none stands);
    ``tolerance`` is as for :class:`~pursuit_ocp.solvers.newton.CondensedNewton`;
    ``v_max`` is the true speed limit (a continuation may raise the barrier's in
    ``fns.par``). A standstill coming (a segment slower than :data:`STANDSTILL` of
    ``v_max`` taking damped steps three times running) ends it early. ``margins``
    (hard margins) keeps the node margin bounds as an active set
    (:mod:`~pursuit_ocp.solvers.node_margins`): a step that would cross one stops on
    it, and it holds until its multiplier turns negative at a minimum.

    Returns
    -------
    tuple
        The last iterate, the status, whether it converged and the number of
        steps taken; ``fns.out`` holds ``(J, domain, g, H)`` there.
    """
    x, trial, out, n = fns.x, fns.trial, fns.out, P.size
    x[:] = P
    fns.eval_fgh()
    not_started = _start_status(out, groups)
    if not_started is not None:
        return x.copy(), not_started[0], not_started[1], 0
    shift, damped, pinned, rounded = 0.0, 0, 0, 0
    start_room = out[1]
    if margins is not None:
        margins.prune(x, groups)
    work = fns.evaluations
    for it in range(max_iter + 1):
        cost, grad = out[0], out[2 : 2 + n].copy()
        if work.exhausted():  # the budget's limit (Evaluations.limit) is spent
            return x.copy(), "work limit", False, it
        if not np.isfinite(out.sum()):  # a NaN or inf: e.g. a moving interval of length 0
            return x.copy(), "derivatives not finite", False, it
        step = newton_step(fns, groups, grad, shift, margins)
        if step is None:
            return x.copy(), "Hessian not positive definite", False, it
        direction, decrement, grad, shift = step
        if decrement <= 0 and margins is not None and margins.release(0.0):
            continue  # not a descent direction: a bound that would rather let go
        # Two decrements running below J's rounding: what gradient is left is the
        # rounding of stiff terms (a turn barrier near its limit), no step can reduce it.
        rounded = rounded + 1 if 0.5 * abs(decrement) <= ROUNDING * max(1.0, abs(cost)) else 0
        if shift == 0.0 and (
            rounded >= 2
            or 0.5 * abs(decrement) <= 1e-3 * tolerance * max(1.0, abs(cost))
            and np.abs(grad).max() <= tolerance
        ):
            if margins is not None and margins.release(tolerance):
                continue  # a bound that would rather let go: the step without it
            return x.copy(), "converged", True, it
        if it == max_iter:
            break
        # The full step is evaluated with derivatives (it is nearly always
        # taken); shorter ones with the cost alone.
        keep = x.copy()
        if _full_step(fns, margins, keep, direction, cost, decrement):
            damped = 0
            continue
        if slowest_speed(fns, keep, v_max) < STANDSTILL:
            damped += 1
            if damped >= 3:
                x[:] = keep
                fns.eval_fgh()
                return x.copy(), "standstill coming", False, it
        alpha, room = backtrack(fns, keep, direction, cost, decrement)
        if alpha is None:
            x[:] = keep
            fns.eval_fgh()
            return x.copy(), "work limit" if work.exhausted() else "line search failed", False, it
        x[:] = trial
        fns.eval_fgh()
        if margins is not None:
            margins.let_go(x)
        # Short steps that end next to a bound without a barrier (a node's margin):
        # the optimum has that bound active, which IPOPT handles.
        pinned = pinned + 1 if alpha < 1e-2 and room < PINNED * start_room else 0
        if pinned >= 3:
            return x.copy(), "a margin bound is active", False, it + 1
    return x.copy(), "max_iter", False, max_iter


def _full_step(
    fns: CondensedFunctions,
    margins: NodeMargins | None,
    keep: np.ndarray,
    direction: np.ndarray,
    cost: float,
    decrement: float,
) -> bool:
    """Take the full step from ``keep`` if it is in the domain with sufficient decrease,
    or the step cut onto the first node bound it meets (:func:`_onto_bound`); True if one
    was taken (``fns.x`` and ``fns.out`` hold the new point). Else ``fns.x`` holds the
    full step's point."""
    np.add(keep, direction, out=fns.trial)
    fns.x[:] = fns.trial
    fns.eval_fgh()
    out = fns.out
    # Below J's rounding the cost cannot judge a step: Newton's model is exact there.
    negligible = 0.5 * decrement <= ROUNDING * max(1.0, abs(cost))
    if out[1] > 0 and (out[0] <= cost - ARMIJO * decrement or negligible):
        if margins is not None:
            margins.let_go(fns.x)
        return True
    if margins is not None and out[1] <= 0:
        return _onto_bound(fns, margins, keep, direction, cost, decrement)
    return False


def _onto_bound(
    fns: CondensedFunctions,
    margins: NodeMargins,
    keep: np.ndarray,
    direction: np.ndarray,
    cost: float,
    decrement: float,
) -> bool:
    """The step cut where it first meets an inactive node bound, if it meets one and
    the cut step is in the domain with sufficient decrease: then the bound joins the
    active set, ``fns.x`` holds the point (``fns.out`` its derivatives) and True is
    returned. Else ``fns.x`` is left at ``keep`` (the derivatives not re-evaluated)."""
    alpha, met = margins.crossing(keep, direction)
    if not met:
        return False
    if alpha > 0.0:
        np.add(keep, alpha * direction, out=fns.x)
        fns.eval_fgh()
        value, room = fns.out[0], fns.out[1]
        if not (room > 0 and value <= cost - ARMIJO * alpha * decrement):
            fns.x[:] = keep
            return False
    else:
        fns.x[:] = keep
        fns.eval_fgh()
    margins.add(met)
    return True


def _start_status(out: np.ndarray, groups: Grouping | None) -> tuple[str, bool] | None:
    """Status and convergence when Newton cannot or need not start from ``out``, else None.

    Outside the domain (no finite cost) it cannot; with every node tied to an end
    point by standing intervals there is nothing free to move.
    """
    if not (out[1] > 0 and np.isfinite(out[0])):
        return "guess outside the domain", False
    if groups is not None and groups.n_groups == 0:  # every node tied to an end
        if groups.standing.all():  # p_0 = p_N: not this path's case
            return "every interval standing", False
        return "converged", True  # nothing free; releases decide
    return None


def newton_step(
    fns: CondensedFunctions,
    groups: Grouping | None,
    grad: np.ndarray,
    shift: float,
    margins: NodeMargins | None = None,
) -> tuple[np.ndarray, float, np.ndarray, float] | None:
    """The Newton direction at the point ``fns.out`` holds the derivatives of.

    The banded Hessian is put together from ``fns.out`` in ``fns.band``, reduced to the
    merged nodes' variables when intervals stand (``groups``), and factorised with
    the Levenberg ``shift`` of the last step to start from. With active node bounds
    (``margins``) the step holds them (:meth:`~pursuit_ocp.solvers.node_margins.NodeMargins.step`)
    and the gradient returned is the Lagrangian's.

    Returns
    -------
    tuple or None
        ``(direction, decrement, grad, shift)``: the direction in all interior nodes,
        the Newton decrement ``-grad . direction``, the gradient in the free
        variables and the shift used; None when no shift made the Hessian
        positive definite.
    """
    n = grad.size
    flat = fns.band.reshape(-1)
    fns.band.fill(0.0)
    flat[fns.band_index] = fns.out[2 + n :]
    band = fns.band
    if groups is not None:  # standing intervals: the merged nodes' variables
        band, grad = groups.reduce_band(band), groups.reduce(grad)
    if margins is not None and margins.active:
        held = margins.step(band, grad, groups, fns.x, shift)
        if held is None:
            return None
        direction, decrement, grad, shift = held
        return (groups.expand(direction) if groups else direction), decrement, grad, shift
    factor, shift = shifted_cholesky(band, shift, fns.evaluations)
    if factor is None:
        return None
    direction, _ = dpbtrs(factor, grad, lower=1)
    direction *= -1.0
    decrement = -float(grad @ direction)
    if groups is not None:
        direction = groups.expand(direction)
    return direction, decrement, grad, shift


def backtrack(
    fns: CondensedFunctions, keep: np.ndarray, direction: np.ndarray, cost: float, decrement: float
) -> tuple[float | None, float]:
    """Armijo backtracking from ``keep`` along ``direction``, halving from 1/2.

    Leaves the accepted point in ``fns.trial`` and returns its step length and
    domain room; the step is None when it fell below :data:`MIN_STEP` or the solve's
    work limit (``fns.evaluations``) is spent.
    """
    alpha = 0.5
    while True:
        np.add(keep, alpha * direction, out=fns.trial)
        fns.eval_f()
        value, room = fns.out_f
        if room > 0 and value <= cost - ARMIJO * alpha * decrement:
            return alpha, room
        alpha *= 0.5
        if alpha < MIN_STEP or fns.evaluations.exhausted():
            return None, room


def slowest_speed(fns: CondensedFunctions, P: np.ndarray, v_max: float) -> float:
    """The slowest moving interval's speed through interior nodes ``P``, over ``v_max``."""
    Y = P.reshape(2, -1, order="F")  # interior nodes; the ends are the start and end
    d = np.empty((2, Y.shape[1] + 1))
    np.subtract(Y[:, 1:], Y[:, :-1], out=d[:, 1:-1])
    d[:, 0], d[:, -1] = Y[:, 0] - fns.par[0:2], fns.par[2:4] - Y[:, -1]
    speed = np.hypot(d[0], d[1])[fns.par[fns.moving_slots] > 0.5]
    h = fns.par[4]
    return float(speed.min() / (h * v_max)) if speed.size else np.inf
