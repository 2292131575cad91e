"""The result JSON of the contract (SCENARIO-SPEC section 3), built from result objects.

Closed loop, each ``replans`` entry also carries :data:`REPLAN_DETAIL_KEYS` (the
plan in force, ``adopted``, ``rejected_plan``, ``predicted``: what the viewer
replays); :func:`compact_replans` leaves them out (``pursuit-solve --compact``).
:func:`write_result_json` writes every non-finite number as ``null``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np

from ..scenario.config import Scenario
from ..scenario.radii import scenario_warnings
from ..version import __version__
from .metrics import Metrics
from ..model.solution import PlanResult, Trajectory

__all__ = [
    "CONTRACT_VERSION",
    "outcome_of",
    "trajectory_to_dict",
    "result_to_dict",
    "write_result_json",
    "EXIT_CODES",
    "REPLAN_DETAIL_KEYS",
    "compact_replans",
    "finite_json",
    "replan_time_metrics",
]

CONTRACT_VERSION = 1

#: Exit code of ``pursuit-solve`` for each outcome.
EXIT_CODES = {"ok": 0, "margin_violated": 1, "missed": 1, "solver_failed": 3}

#: The keys of a ``replans`` entry that only the viewer needs (``--compact`` drops them).
REPLAN_DETAIL_KEYS = ("plan", "adopted", "rejected_plan", "predicted")


def _finite_or_none(value: float) -> Optional[float]:
    return float(value) if value is not None and math.isfinite(value) else None


def outcome_of(
    plan: Optional[PlanResult], metrics: Optional[Metrics], *, flown: bool = False
) -> str:
    """The outcome word of the contract for a plan and its metrics.

    Parameters
    ----------
    plan : PlanResult or None
        The (first full-horizon) plan; None when none was made.
    metrics : Metrics or None
        Of the plan, or of the executed path in closed loop.
    flown : bool, optional
        A closed-loop mission flew adopted plans, even if none of them converged (each a
        feasible iterate adopted at a deadline): a plan was produced, so what it flew
        decides.

    Returns
    -------
    str
        ``solver_failed`` without a converged plan (and nothing ``flown``): the contract's
        "no plan could be produced"; else ``margin_violated``, ``missed`` or ``ok`` from
        the metrics (violations take precedence).
    """
    if metrics is None or not flown and (plan is None or not plan.success):
        return "solver_failed"
    if metrics.margin_violations:
        return "margin_violated"
    if not metrics.intercepted:
        return "missed"
    return "ok"


def trajectory_to_dict(traj: Trajectory) -> dict[str, list[float]]:
    """``{'t', 'x', 'y', 'v', 'theta'}`` as lists of floats."""
    return {
        k: np.asarray(getattr(traj, k), dtype=float).tolist() for k in ("t", "x", "y", "v", "theta")
    }


def _plan_dict(plan: PlanResult) -> dict[str, Any]:
    st = plan.stats
    samples = (
        trajectory_to_dict(plan.trajectory)
        if plan.trajectory is not None
        else {k: [] for k in ("t", "x", "y", "v", "theta")}
    )
    out: dict[str, Any] = {"method": plan.method, **samples, "cost": _finite_or_none(plan.cost)}
    out["solver"] = {
        "name": st.name,
        "status": st.status,
        "iterations": int(st.iterations),
        "solve_time_s": float(st.solve_time_s),
        "build_time_s": float(st.build_time_s),
        "n_starts": int(st.n_starts),
        "n_local_optima": int(st.n_local_optima),
        "local_optima_costs": [float(c) for c in st.local_optima_costs],
        "message": plan.message,
    }
    return out


def result_to_dict(
    scenario: Scenario,
    plan: Optional[PlanResult],
    metrics: Optional[Metrics],
    *,
    executed: Optional[Trajectory] = None,
    replans: Optional[Sequence[dict[str, Any]]] = None,
    cross_check: Optional[dict[str, Any]] = None,
    compact: bool = False,
) -> dict[str, Any]:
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
    compact : bool, optional
        Leave the :data:`REPLAN_DETAIL_KEYS` out of the ``replans`` entries.

    Returns
    -------
    dict
        The contract's keys, and ``warnings``: a list of ``{kind, key, message}``
        (:func:`~pursuit_ocp.scenario.radii.scenario_warnings`; empty when none).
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
        "warnings": [w.to_dict() for w in scenario_warnings(scenario)],
    }
    if replans is not None:
        out["replans"] = compact_replans(replans) if compact else list(replans)
        if out["metrics"] is not None:
            out["metrics"].update(replan_time_metrics(replans))
    return out


def replan_time_metrics(replans: Sequence[dict[str, Any]]) -> dict[str, Optional[float]]:
    """The distribution of ``replans[].replan_time_s`` after the mission's first plan.

    The first plan (made at the mission's start, before the robot moves, without the
    replan budget) is left out. Over one mission's few replans p99 is close to the max;
    it means something only pooled over missions (``benchmarks/replan_speed.py``).

    Returns
    -------
    dict
        ``replan_time_p50``, ``replan_time_p99``, ``replan_time_max`` (s; None when no
        replan followed the first plan).
    """
    first = replans[0]["t"] if replans else 0.0
    times = [
        float(r["replan_time_s"])
        for r in replans
        if r["t"] > first + 1e-9 and r.get("replan_time_s") is not None
    ]
    if not times:
        return {"replan_time_p50": None, "replan_time_p99": None, "replan_time_max": None}
    p50, p99 = np.percentile(times, [50, 99])
    return {
        "replan_time_p50": float(p50),
        "replan_time_p99": float(p99),
        "replan_time_max": float(max(times)),
    }


def compact_replans(replans: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The ``replans`` entries without :data:`REPLAN_DETAIL_KEYS`.

    Parameters
    ----------
    replans : sequence of dict
        ``MissionResult.replans``.

    Returns
    -------
    list of dict
        Copies; the other keys as they are.
    """
    return [{k: v for k, v in r.items() if k not in REPLAN_DETAIL_KEYS} for r in replans]


def finite_json(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, +-inf) replaced by None, recursively
    through dicts, lists and tuples (tuples become lists; numpy scalars and arrays become
    Python numbers and lists). Other values are returned as they are."""
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biuf" and bool(np.isfinite(value).all()):
            return value.tolist()  # what the element-wise walk gives, at numpy speed
        return finite_json(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_result_json(result: dict[str, Any], path: Union[str, Path]) -> Path:
    """Write a result object as strict JSON: every NaN or infinity, at any depth, is
    written as ``null`` (:func:`finite_json`), so browsers' ``JSON.parse`` and strict
    readers accept the file.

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
    path.write_text(json.dumps(finite_json(result), indent=1, allow_nan=False) + "\n")
    return path
