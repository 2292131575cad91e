"""The viewer's details of one replan: the plans and the predictions on the plan's grid.

:func:`replan_details` -- the :data:`DETAIL_KEYS` of one ``replans`` entry (the plan in
force, whether it was adopted, a rejected plan, the predictions sampled on the grid of
the plan made). Nothing decides on them: :class:`~pursuit_ocp.mission.replan.Replanner`
fills them in when its entries are read, outside the replan's time.

Units: s, m, m/s, rad.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..evaluation.results import REPLAN_DETAIL_KEYS as DETAIL_KEYS, finite_json
from ..model.problem import ProblemData
from ..model.solution import Trajectory

__all__ = ["replan_details", "DETAIL_KEYS", "TRACK_KEYS"]

#: The arrays of a trajectory a ``replans`` entry records (:func:`_track`).
TRACK_KEYS = ("t", "x", "y", "v", "theta")


def _track(traj: Trajectory) -> dict:
    """``{'t', 'x', 'y', 'v', 'theta'}`` of a trajectory as lists of floats (s, m, m/s, rad),
    a non-finite value as None."""
    return {k: finite_json(np.asarray(getattr(traj, k), dtype=float)) for k in TRACK_KEYS}


def replan_details(
    data: ProblemData, in_force: Trajectory, adopted: bool, rejected: Optional[Trajectory]
) -> dict:
    """The viewer's additions to one ``replans`` entry (:data:`DETAIL_KEYS`).

    Parameters
    ----------
    data : ProblemData
        The replan's problem (its predictions and margins).
    in_force : Trajectory
        The plan in force after the replan (adopted, kept, or the hold stand-in).
    adopted : bool
        Whether this replan's plan was adopted.
    rejected : Trajectory or None
        The last plan computed and rejected, if one was (not when adopted).

    Returns
    -------
    dict
        ``plan`` {t, x, y, v, theta} (lists, s, m, m/s, rad); ``adopted``;
        ``rejected_plan`` (the same shape, or None); ``predicted``:
        ``{'target': {t, x, y}, 'obstacles': {name: {t, x, y, margin}}}`` sampled on
        the grid of the plan made at this replan (the adopted or rejected one;
        without either, or with a non-finite grid, the plan in force from the replan
        time on, the replan time first), ``margin`` in m.
    """
    made = in_force if adopted else rejected
    if made is not None and np.all(np.isfinite(made.t)):
        grid = np.asarray(made.t, dtype=float)
    else:
        later = np.asarray(in_force.t, dtype=float)
        grid = np.concatenate([[data.t0], later[later > data.t0]])

    def sampled(positions) -> dict:
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        return finite_json({"t": grid, "x": pos[:, 0], "y": pos[:, 1]})

    obstacles = {
        name: {**sampled(pos), "margin": finite_json(float(data.margins[i]))}
        for i, (name, pos) in enumerate(zip(data.names, data.obstacle_positions(grid)))
    }
    return {
        "plan": _track(in_force),
        "adopted": bool(adopted),
        "rejected_plan": _track(rejected) if rejected is not None else None,
        "predicted": {"target": sampled(data.target(grid)), "obstacles": obstacles},
    }
