"""Evaluation against the ground truth, independent of the solvers, and the result JSON.

* :mod:`.metrics` -- :func:`compute_metrics`: the contract's metrics of a trajectory;
* :mod:`.cost` -- :func:`plan_cost`: the cost J of eq. (5) of a plan, by quadrature;
* :mod:`.results` -- the contract's result JSON of a run.
"""

from .cost import plan_cost, plan_cost_terms
from .metrics import (
    DEFAULT_DENSE_DT,
    DEFAULT_SAMPLES_PER_INTERVAL,
    MAX_DENSE_POINTS,
    Metrics,
    compute_metrics,
    dense_time_grid,
)
from .results import (
    CONTRACT_VERSION,
    EXIT_CODES,
    outcome_of,
    result_to_dict,
    trajectory_to_dict,
    write_result_json,
)

__all__ = [
    "Metrics",
    "compute_metrics",
    "dense_time_grid",
    "DEFAULT_SAMPLES_PER_INTERVAL",
    "DEFAULT_DENSE_DT",
    "MAX_DENSE_POINTS",
    "plan_cost",
    "plan_cost_terms",
    "CONTRACT_VERSION",
    "EXIT_CODES",
    "outcome_of",
    "result_to_dict",
    "trajectory_to_dict",
    "write_result_json",
]
