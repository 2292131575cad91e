"""The result JSON of the contract (SCENARIO-SPEC section 3), built from result objects."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np

from ..scenario.config import Scenario
from ..version import __version__
from .metrics import Metrics
from ..model.solution import PlanResult, Trajectory

__all__ = ["CONTRACT_VERSION", "outcome_of", "trajectory_to_dict", "result_to_dict",
           "write_result_json", "EXIT_CODES"]

CONTRACT_VERSION = 1

#: Exit code of ``pursuit-solve`` for each outcome.
EXIT_CODES = {"ok": 0, "margin_violated": 1, "missed": 1, "solver_failed": 3}


def _finite_or_none(value: float) -> Optional[float]:
    return float(value) if value is not None and math.isfinite(value) else None


def outcome_of(plan: Optional[PlanResult], metrics: Optional[Metrics]) -> str:
    """The outcome word of the contract for a plan and its metrics.

    Parameters
    ----------
    plan : PlanResult or None
        The (first full-horizon) plan; None when none was made.
    metrics : Metrics or None
        Of the plan, or of the executed path in closed loop.

    Returns
    -------
    str
        ``solver_failed`` without a converged plan, else ``margin_violated``,
        ``missed`` or ``ok`` from the metrics (violations take precedence).
    """
    if plan is None or not plan.success or metrics is None:
        return "solver_failed"
    if metrics.margin_violations:
        return "margin_violated"
    if not metrics.intercepted:
        return "missed"
    return "ok"


def trajectory_to_dict(traj: Trajectory) -> dict[str, list[float]]:
    """``{'t', 'x', 'y', 'v', 'theta'}`` as lists of floats."""
    return {k: np.asarray(getattr(traj, k), dtype=float).tolist()
            for k in ("t", "x", "y", "v", "theta")}


def _plan_dict(plan: PlanResult) -> dict[str, Any]:
    st = plan.stats
    samples = trajectory_to_dict(plan.trajectory) if plan.trajectory is not None else {
        k: [] for k in ("t", "x", "y", "v", "theta")}
    out: dict[str, Any] = {"method": plan.method, **samples, "cost": _finite_or_none(plan.cost)}
    out["solver"] = {
        "name": st.name, "status": st.status, "iterations": int(st.iterations),
        "solve_time_s": float(st.solve_time_s), "build_time_s": float(st.build_time_s),
        "n_starts": int(st.n_starts), "n_local_optima": int(st.n_local_optima),
        "local_optima_costs": [float(c) for c in st.local_optima_costs],
        "message": plan.message,
    }
    return out


def result_to_dict(scenario: Scenario, plan: Optional[PlanResult], metrics: Optional[Metrics], *,
                   executed: Optional[Trajectory] = None,
                   replans: Optional[Sequence[dict[str, Any]]] = None,
                   cross_check: Optional[dict[str, Any]] = None) -> dict[str, Any]:
    """The contract's JSON object for one run.

    Parameters
    ----------
    scenario : Scenario
    plan : PlanResult or None
        The (first full-horizon) plan.
    metrics : Metrics or None
        Metrics of ``executed`` when given, else of the plan.
    executed : Trajectory, optional
        What the robot drove (closed loop).
    replans : sequence of dict, optional
        One entry per replan (closed loop).
    cross_check : dict, optional
        From :func:`pursuit_ocp.planning.certify.cross_check`.
    """
    out: dict[str, Any] = {
        "contract": CONTRACT_VERSION,
        "pursuit_ocp_version": __version__,
        "scenario": scenario.name,
        "mode": scenario.controller.mode,
        "outcome": outcome_of(plan, metrics),
        "plan": _plan_dict(plan) if plan is not None else None,
        "executed": trajectory_to_dict(executed) if executed is not None else None,
        "metrics": metrics.to_dict() if metrics is not None else None,
        "cross_check": cross_check,
    }
    if replans is not None:
        out["replans"] = list(replans)
    return out


def write_result_json(result: dict[str, Any], path: Union[str, Path]) -> Path:
    """Write a result object as JSON (strict: no NaN or infinity).

    Parameters
    ----------
    result : dict
        From :func:`result_to_dict` (or any JSON-able mapping).
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    return path
