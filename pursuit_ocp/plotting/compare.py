"""Figure of several methods' executed trajectories side by side (the paper's Figs. 9-11)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from ..model.solution import Trajectory
from ..scenario.config import Scenario
from .drawing import (
    PURSUER,
    draw_target_path,
    extra_colour,
    figure_with_panels,
    label_plane,
    output_path,
    save_png,
    tracking_error,
)

__all__ = ["plot_comparison"]

#: Fixed colours of the known methods; others cycle through the extra colours.
METHOD_COLOURS = {
    "log-barrier": PURSUER,
    "apf": "#1f77b4",
    "deviated-pursuit": "#2ca02c",
    "rendezvous": "#8c564b",
    "icqo": "#ff7f0e",
}


def plot_comparison(
    scenario: Scenario, executed, path, *, metrics=None, title: Optional[str] = None
) -> Path:
    """Write a PNG comparing methods' executed trajectories (the paper's Figs. 9-11).

    (a) the x-y plane: each method's path, the target's and obstacles' true
    paths, each obstacle's margin at its start and end; (b) tracking error
    ``|p - p_tar|`` against the true target; (c) the control-effort rate
    ``v^2``; (d) the angular rate ``omega = d theta / dt``.

    Parameters
    ----------
    scenario : Scenario
    executed : Mapping[str, Trajectory]
        Method name -> executed trajectory (s, m, m, m/s, rad).
    path : str or Path
        Output PNG file; parent directories are created.
    metrics : Mapping[str, Metrics], optional
        Shown in the legend (RMSTE, CE).
    title : str, optional

    Returns
    -------
    Path
    """
    from matplotlib.patches import Circle

    path = output_path(path)
    fig, ax_xy, (ax_e, ax_c, ax_w) = figure_with_panels(3, figsize=(13.0, 8.0), xy_width=1.3)
    t_end = max(float(tr.t[-1]) for tr in executed.values())
    tt = np.linspace(0.0, t_end, 600)
    for obs in scenario.obstacles:
        po = obs.motion.position(tt)
        ax_xy.plot(po[:, 0], po[:, 1], color="0.5", lw=1.0)
        for q, ls in ((po[0], ":"), (po[-1], "--")):
            ax_xy.add_patch(Circle(q, obs.margin, fill=False, ls=ls, lw=0.8, color="0.4"))
        ax_xy.annotate(obs.name, po[0], xytext=(4, 4), textcoords="offset points", fontsize=7)
    draw_target_path(ax_xy, scenario.target.motion.position(tt), start_ms=5)
    for k, (name, tr) in enumerate(executed.items()):
        label = name
        if metrics is not None and name in metrics:
            label += f" (RMSTE {metrics[name].rmste:.2f} m, CE {metrics[name].ce:.2f})"
        _draw_method(
            ax_xy,
            (ax_e, ax_c, ax_w),
            scenario,
            tr,
            label,
            METHOD_COLOURS.get(name, extra_colour(k)),
        )
    label_plane(ax_xy, adjustable="datalim")
    ax_xy.legend(loc="best", fontsize=8)
    ax_e.axhline(scenario.mission.intercept_radius, color="k", ls=":", lw=0.8)
    ax_e.set_ylabel("tracking error [m]")
    ax_c.set_ylabel("CE rate v^2 [m^2/s^2]")
    ax_w.set_ylabel("angular rate [rad/s]")
    ax_w.set_xlabel("t [s]")
    for ax in (ax_xy, ax_e, ax_c, ax_w):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{scenario.name}: methods compared closed loop", fontsize=10)
    return save_png(fig, path)


def _draw_method(
    ax_xy, time_axes, scenario: Scenario, tr: Trajectory, label: str, col: str
) -> None:
    """One method: its path and end, tracking error, ``v^2`` and angular rate."""
    ax_e, ax_c, ax_w = time_axes
    ax_xy.plot(tr.x, tr.y, color=col, lw=1.6, label=label)
    ax_xy.plot(tr.x[-1], tr.y[-1], "*", color=col, ms=9)
    ax_e.plot(*tracking_error(scenario, tr), color=col, lw=1.3)
    ax_c.plot(tr.t, tr.v**2, color=col, lw=1.3)
    omega = np.diff(np.unwrap(tr.theta)) / np.diff(tr.t)
    ax_w.plot(0.5 * (tr.t[1:] + tr.t[:-1]), omega, color=col, lw=1.0)
