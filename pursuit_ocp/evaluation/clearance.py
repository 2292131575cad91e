"""True-shape clearance: the least gap between the pursuer's body and a shaped obstacle.

The plan and ``msm`` work with the representative circle; ``shape_clearance``
(``metrics.shape_clearance[name]``, m) measures against the obstacle's true
outline (:class:`~pursuit_ocp.scenario.shapes.Shape`, posed by its reference
law and orientation at every time): the distance from the pursuer's centre to
the outline's polygon, computed with shapely, minus the pursuer's radius. It
is 0 - radius or less when the centre is inside the shape (shapely's distance
to a polygon is 0 inside), negative whenever the two bodies overlap.

The dense grid gives candidates; the smallest is refined by a bounded scalar
minimisation on its bracketing interval. Units: m, s.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.optimize import minimize_scalar

from ..model.solution import FloatArray, Trajectory
from ..scenario.config import Obstacle

__all__ = ["shape_clearance"]


def shape_clearance(
    traj: Trajectory,
    obstacle: Obstacle,
    pursuer_radius: float,
    grid: FloatArray,
    p_dense: FloatArray,
) -> tuple[float, float]:
    """The least gap between the pursuer's disc and the obstacle's true shape.

    Parameters
    ----------
    traj : Trajectory
        The pursuer, read as a polyline in (t, x, y).
    obstacle : Obstacle
        With a ``shape``.
    pursuer_radius : float
        m.
    grid : ndarray, shape (n,)
        Dense times, s.
    p_dense : ndarray, shape (n, 2)
        The pursuer's positions at ``grid``, m.

    Returns
    -------
    clearance : float
        m.
    t : float
        When it is attained, s.
    """
    shape, law = obstacle.shape, obstacle.body_motion
    assert shape is not None, "shape_clearance needs a shaped obstacle"

    def gaps(times: FloatArray, points: FloatArray) -> FloatArray:
        polys = shapely.polygons(shape.world_outline(law, times))
        out: FloatArray = shapely.distance(shapely.points(points), polys) - pursuer_radius
        return out

    d = gaps(grid, p_dense)
    i = int(np.argmin(d))
    best, t_best = float(d[i]), float(grid[i])
    if grid.size < 3:
        return best, t_best

    def at(s: float) -> float:
        q = np.array([[np.interp(s, traj.t, traj.x), np.interp(s, traj.t, traj.y)]])
        return float(gaps(np.array([s]), q)[0])

    lo, hi = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, grid.size - 1)])
    res = minimize_scalar(
        at, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10, "maxiter": 200}
    )
    if res.fun < best:
        best, t_best = float(res.fun), float(res.x)
    return best, t_best
