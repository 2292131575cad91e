"""The standstill active set of the condensed Newton solver.

Standing still (``v_k = 0``, the bound ``v >= 0`` of the control formulation
active) is a kink of ``|p_k+1 - p_k|``, where Newton's method
(:mod:`pursuit_ocp.solvers.newton`) cannot go. It is handled as an active set
(:mod:`pursuit_ocp.solvers.standstill` merges the nodes of standing intervals):
an interval the search drives to a standstill is made to stand, and one that
would rather move is released (:func:`~pursuit_ocp.solvers.standstill.releases`,
the subgradient test of the kink). A guess outside the domain is entered by
continuation (:func:`~pursuit_ocp.solvers.continuation.enter_domain`).

A standing set is not visited twice. An optimum that crawls (intervals slower than
:data:`STANDSTILL` of v_max, not standing) is neither standing nor moving to this
search: made to stand, the test releases them; released, the search drives them back
to a standstill. Before this rule the set then cycled between two standing sets to the
solve's limit ("active set did not settle", or the step limit, then an IPOPT
failover): 13 of 169 warm replans of hard missions 0-7, 212, 224, 246 and 294,
replayed without a budget. When a minimum's standing set was a minimum's before, the
best minimum of the cycle is returned as :data:`HELD`, a success: its crawl is held
standing, so its cost may be a little above the crawl's (on those 13 replans within
2e-4 relative of IPOPT's from the same guess, and below it on 6; within 1e-6 on the
random scenarios of the tests). Without a budget the search also fails over to IPOPT
from the guess and keeps the better (:mod:`pursuit_ocp.planning.starts`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .condensed import CondensedFunctions
from .continuation import enter_domain
from .standstill import merged, releases, split
from ..model.problem import ProblemData

__all__ = ["solve_with_active_set", "STANDSTILL", "ACTIVE_SET_CHANGES", "SPLIT", "HELD"]

#: Slower than this fraction of v_max, damped steps mean a standstill optimum
#: is being approached (v = 0 is a kink here): IPOPT handles that better.
STANDSTILL = 0.02
#: Most changes of the standing set in one solve, and the length (in units of
#: h v_max) by which a released interval's nodes are split apart.
ACTIVE_SET_CHANGES, SPLIT = 12, 0.05
#: The status of the best minimum of a cycle of standing sets (see the module docstring).
HELD = "converged, a standstill held"


def solve_with_active_set(
    iterate: Callable,
    set_standing: Callable[[np.ndarray], None],
    fns: CondensedFunctions,
    X0: np.ndarray,
    data: ProblemData,
    ref: np.ndarray,
    max_iter: int,
    safety_epsilon: float,
) -> tuple[np.ndarray, np.ndarray, str, bool, int]:
    """Newton's method with the standing intervals as an active set.

    Intervals of zero length in the guess ``X0`` (2, N+1) stand still; an interval that a
    damped search drives towards a standstill (:data:`STANDSTILL`) is made
    to stand; at a minimum with the standing ones fixed, one that would
    rather move — splitting its nodes lowers the rest of the cost faster
    than its velocity barrier rises, ``|dJ/d split| > w_v / v_max`` — is
    released. ``iterate(P, max_iter=...)`` is damped Newton on ``fns`` from
    interior nodes, as for :func:`~pursuit_ocp.solvers.continuation.enter_domain`
    (which enters a guess outside the domain, with ``safety_epsilon``);
    ``set_standing(standing)`` puts a standing set into ``fns``; all rounds
    share the ``max_iter`` Newton steps.

    Returns
    -------
    tuple
        The nodes ``X`` (2, N+1) reached (its end points the start and the
        target at ``t_final``), the standing intervals (N,) there, the status,
        whether it converged and the Newton steps taken.
    """
    X = np.array(X0, dtype=float)
    N = X.shape[1] - 1
    X[:, 0], X[:, -1] = data.start, ref[0:2, -1]
    unit = fns.par[4] * data.v_max  # h v_max, m
    step = X[:, 1:] - X[:, :-1]
    standing = step[0] ** 2 + step[1] ** 2 < (STANDSTILL * unit) ** 2
    X = merged(X, standing)
    total = 0
    seen: set[bytes] = set()  # the standing sets of the minima so far
    best: tuple[float, np.ndarray, np.ndarray] = (np.inf, X, standing)  # J, X, standing
    for _ in range(ACTIVE_SET_CHANGES + 1):
        set_standing(standing)
        budget = max_iter - total  # all rounds share one iteration limit
        P, status, converged, it = iterate(X[:, 1:-1].ravel(order="F"), max_iter=budget)
        if status == "guess outside the domain":
            P, status, converged, it = enter_domain(
                iterate, fns, X, data, ref, budget, safety_epsilon
            )
        total += it
        X = np.column_stack([X[:, 0], P.reshape(2, N - 1, order="F"), X[:, -1]])
        if total >= max_iter and not converged:
            return X, standing, status, False, total
        if status == "standstill coming":
            speed = np.hypot(*np.diff(X, axis=1)) / unit
            more = standing | (speed < STANDSTILL)
            if not (more & ~standing).any():
                return X, standing, "standstill coming, nothing to stop", False, total
            standing = more
            X = merged(X, standing)
            continue
        if not converged:
            return X, standing, status, False, total
        release = releases(fns.out[2 : 2 + P.size], standing, data.w_v / data.v_max)
        if not release:
            return X, standing, status, True, total
        if float(fns.out[0]) < best[0]:
            best = (float(fns.out[0]), X.copy(), standing.copy())
        if standing.tobytes() in seen:  # a cycle: its best minimum, evaluated in fns
            X, standing = best[1], best[2]
            set_standing(standing)
            fns.x[:] = X[:, 1:-1].ravel(order="F")
            fns.eval_fgh()
            return X, standing, HELD, True, total
        seen.add(standing.tobytes())
        before = standing.copy()  # each split measured on the round's runs
        for k, direction in release:
            X = split(X, before, k, direction * SPLIT * unit)
            standing[k] = False
    return X, standing, "active set did not settle", False, total
