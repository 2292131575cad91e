"""Drawing steps shared by the figures: colours, figure set-up, scene elements.

Matplotlib is imported inside the functions that need it, so importing this
module never imports matplotlib.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Optional, Union

import numpy as np

from ..evaluation.metrics import dense_time_grid
from ..model.solution import FloatArray, Trajectory
from ..scenario.config import Obstacle, Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

PathLike = Union[str, Path]

#: Colour of the pursuer (magenta).
PURSUER = "#d000d0"
#: Colour of the target (dark grey).
TARGET = "0.25"
#: Colours of the obstacles, in the scenario's order.
OBSTACLE_COLOURS = ("#1f77b4", "#2ca02c", "#ff7f0e", "#8c564b", "#17becf", "#bcbd22", "#7f7f7f")
#: Colours of secondary trajectories (other plans, other methods).
EXTRA_COLOURS = ("#9467bd", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#8c564b")


def obstacle_colour(j: int) -> str:
    """Colour of the ``j``-th obstacle (cycling through :data:`OBSTACLE_COLOURS`)."""
    return OBSTACLE_COLOURS[j % len(OBSTACLE_COLOURS)]


def extra_colour(j: int) -> str:
    """Colour of the ``j``-th secondary trajectory (cycling through :data:`EXTRA_COLOURS`)."""
    return EXTRA_COLOURS[j % len(EXTRA_COLOURS)]


def output_path(path: PathLike) -> Path:
    """``path`` as a :class:`~pathlib.Path`, with its parent directories created."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def save_png(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` as PNG and return ``path``."""
    fig.savefig(path, format="png")
    return path


def figure_with_panels(
    n_rows: int, *, figsize: tuple[float, float] = (13.0, 7.5), xy_width: float = 1.45
) -> tuple[Figure, Axes, list[Axes]]:
    """A figure with the x-y plane on the left and ``n_rows`` time panels on the right.

    Parameters
    ----------
    n_rows : int
        Number of time panels, stacked; all share the first one's time axis.
    figsize : (float, float)
        Inches.
    xy_width : float
        Width of the x-y column relative to the time column.

    Returns
    -------
    (Figure, Axes, list of Axes)
        The figure, the x-y axes and the time axes top to bottom.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=110, layout="constrained")
    gs = fig.add_gridspec(n_rows, 2, width_ratios=(xy_width, 1.0))
    ax_xy = fig.add_subplot(gs[:, 0])
    first = fig.add_subplot(gs[0, 1])
    rest = [fig.add_subplot(gs[i, 1], sharex=first) for i in range(1, n_rows)]
    return fig, ax_xy, [first] + rest


def dense_grid(traj: Trajectory, n_min: int = 400) -> FloatArray:
    """Plotting times of ``traj``: its samples, refined, at least ``n_min`` points, s."""
    grid = dense_time_grid(traj.t, samples_per_interval=4, dense_dt=0.02, max_points=20_000)
    if grid.size < n_min:
        grid = np.union1d(grid, np.linspace(traj.t[0], traj.t[-1], n_min))
    return grid


def tracking_error(scenario: Scenario, traj: Trajectory) -> tuple[FloatArray, FloatArray]:
    """``(g, |p - p_tar|)`` on :func:`dense_grid` times ``g`` against the true target, (s, m)."""
    g = dense_grid(traj)
    s = traj.sample(g)
    ptar = scenario.target.motion.position(g)
    return g, np.hypot(s["x"] - ptar[:, 0], s["y"] - ptar[:, 1])


def speed_line(ax: Axes, traj: Trajectory, **kw: Any) -> None:
    """Plot ``v`` against ``t``: steps for held controls, a polyline otherwise."""
    if traj.piecewise_constant_controls:
        ax.step(traj.t, traj.v, where="post", **kw)
    else:
        ax.plot(traj.t, traj.v, **kw)


def draw_obstacle_path(
    ax: Axes, obstacle: Obstacle, tt: FloatArray, colour: str, **line: Any
) -> None:
    """An obstacle's true path over times ``tt`` (s) and its start marker."""
    po = obstacle.motion.position(tt)
    ax.plot(po[:, 0], po[:, 1], color=colour, **line)
    ax.plot(po[0, 0], po[0, 1], "o", color=colour, ms=4)


def draw_obstacle_at(
    ax: Axes,
    obstacle: Obstacle,
    centre: FloatArray,
    colour: str,
    *,
    violated: bool,
    lw: float,
    alpha: float,
    t: Optional[float] = None,
) -> None:
    """An obstacle at ``centre`` (m): dashed margin circle (red if violated), filled body.

    A shaped obstacle's body is its true shape, posed at time ``t`` (s; required
    for it), inside its representative circle (thin, dotted).
    """
    from matplotlib.patches import Circle, Polygon

    # Circle's stub says xy: tuple[float, float]; any 2-sequence (an (2,) array) works.
    ax.add_patch(
        Circle(
            centre,  # type: ignore[arg-type]
            obstacle.margin,
            fill=False,
            ls="--",
            lw=lw,
            color="red" if violated else colour,
        )
    )
    if obstacle.shape is None or t is None:
        ax.add_patch(
            Circle(
                centre,  # type: ignore[arg-type]
                obstacle.radius,
                color=colour,
                alpha=alpha,
            )
        )
        return
    ax.add_patch(
        Circle(
            centre,  # type: ignore[arg-type]
            obstacle.radius,
            fill=False,
            ls=":",
            lw=0.8,
            color=colour,
        )
    )
    outline = obstacle.shape.world_outline(obstacle.body_motion, [t])[0]
    ax.add_patch(Polygon(outline, closed=True, color=colour, alpha=alpha))


def draw_target_path(ax: Axes, pt: FloatArray, *, start_ms: float) -> None:
    """The target's true path ``pt`` (n, 2), m, dashed, with its start marker."""
    ax.plot(pt[:, 0], pt[:, 1], "--", color=TARGET, lw=1.3, label="target")
    ax.plot(pt[0, 0], pt[0, 1], "o", color=TARGET, ms=start_ms)


def draw_intercept_ball(ax: Axes, centre: FloatArray, radius: float) -> None:
    """The interception ball of ``radius`` (m) about the target's final position."""
    from matplotlib.patches import Circle

    ax.add_patch(
        Circle(
            centre,  # type: ignore[arg-type]  # stub: xy a tuple; (2,) array works
            radius,
            fill=False,
            color=TARGET,
            lw=0.8,
            ls=":",
        )
    )


def draw_pursuer_path(ax: Axes, traj: Trajectory, *, label: str, end_ms: float) -> None:
    """The pursuer's path (thick magenta) with start (square) and end (star) markers."""
    ax.plot(traj.x, traj.y, color=PURSUER, lw=2.0, label=label)
    ax.plot(traj.x[0], traj.y[0], "s", color=PURSUER, ms=6)
    ax.plot(traj.x[-1], traj.y[-1], "*", color=PURSUER, ms=end_ms)


def label_plane(ax: Axes, *, adjustable: Literal["box", "datalim"]) -> None:
    """Equal aspect and metre labels on the x-y axes."""
    ax.set_aspect("equal", adjustable=adjustable)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
