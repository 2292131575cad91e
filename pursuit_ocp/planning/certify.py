"""Certifying a direct plan with the indirect method.

:func:`certify` re-solves a direct plan (:func:`~pursuit_ocp.planning.multistart.plan_direct`)
on a finer grid, seeds the PMP boundary value problem
(:func:`~pursuit_ocp.solvers.bvp.solve_indirect`) with it, and reports the
contract's ``cross_check`` object (:func:`cross_check`) for ``solver.method: both``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.problem import ProblemData
from ..model.solution import FloatArray, PlanResult
from ..solvers.bvp import IndirectPlan, solve_indirect
from .initial import guess_from_path
from .multistart import plan_direct

__all__ = ["certify", "cross_check"]


def _positions(plan: PlanResult, t: FloatArray) -> FloatArray:
    """Positions (len(t), 2) m of a plan at times ``t`` (s): an indirect plan through
    ``solve_bvp``'s dense interpolant, any other as its trajectory."""
    sol = plan.bvp if isinstance(plan, IndirectPlan) and plan.method == "indirect" else None
    if sol is not None and getattr(sol, "sol", None) is not None and np.all(np.isfinite(sol.y)):
        return sol.sol(t)[0:2].T
    s = plan.sample(t)
    return np.column_stack([s["x"], s["y"]])


def cross_check(direct: PlanResult, indirect: PlanResult, *, n_dense: int = 4001) -> dict[str, Any]:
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
    out: dict[str, Any] = {
        "indirect_status": indirect.status,
        "max_position_diff": None,
        "cost_rel_diff": None,
        "indirect": None,
    }
    tr_i = indirect.trajectory
    if tr_i is not None:
        lam = (
            np.asarray(indirect.costates)
            if indirect.costates is not None
            else np.full((tr_i.t.size, 2), np.nan)
        )
        out["indirect"] = {
            "t": tr_i.t.tolist(),
            "x": tr_i.x.tolist(),
            "y": tr_i.y.tolist(),
            "v": tr_i.v.tolist(),
            "theta": tr_i.theta.tolist(),
            "lambda1": lam[:, 0].tolist(),
            "lambda2": lam[:, 1].tolist(),
            "cost": float(indirect.cost),
        }
    if tr_i is not None and direct.trajectory is not None:
        tr_d = direct.trajectory
        lo, hi = max(tr_d.t[0], tr_i.t[0]), min(tr_d.t[-1], tr_i.t[-1])
        t = np.union1d(np.linspace(lo, hi, n_dense), np.concatenate([tr_d.t, tr_i.t]))
        t = t[(t >= lo) & (t <= hi)]
        diff = _positions(direct, t) - _positions(indirect, t)
        out["max_position_diff"] = float(np.max(np.hypot(diff[:, 0], diff[:, 1])))
        if np.isfinite(direct.cost) and np.isfinite(indirect.cost):
            out["cost_rel_diff"] = float(
                abs(direct.cost - indirect.cost) / max(abs(indirect.cost), 1e-12)
            )
    return out


def certify(data: ProblemData, plan: PlanResult, *, refine: int = 4) -> dict[str, Any]:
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
    plan_tr = plan.trajectory
    assert plan_tr is not None  # a successful plan (the caller checks)
    nodes = refine * (plan_tr.t.size - 1)
    t = np.linspace(data.t0, data.t_final, nodes + 1)
    s = plan_tr.sample(t)
    guess = guess_from_path(np.vstack([s["x"], s["y"]]), (data.t_final - data.t0) / nodes, "refine")
    fine = plan_direct(data, nodes=nodes, initial_guesses=(guess,))
    reference = fine if fine.success else plan
    indirect = solve_indirect(data, seed=reference)
    out = cross_check(reference, indirect)
    at_plan = cross_check(plan, indirect)
    assert reference.trajectory is not None  # fine succeeded, or it is plan
    out.update(
        direct_nodes=int(reference.trajectory.t.size - 1),
        plan_max_position_diff=at_plan["max_position_diff"],
        plan_cost_rel_diff=at_plan["cost_rel_diff"],
    )
    return out
