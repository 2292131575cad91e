"""Figure of one plan against target and obstacles (the paper's Fig. 4)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..evaluation.metrics import Metrics, compute_metrics
from ..model.solution import Trajectory
from ..scenario.config import Scenario
from .drawing import (
    PURSUER,
    TARGET,
    dense_grid,
    draw_intercept_ball,
    draw_obstacle_at,
    draw_obstacle_path,
    draw_pursuer_path,
    draw_target_path,
    extra_colour,
    figure_with_panels,
    label_plane,
    obstacle_colour,
    output_path,
    save_png,
    speed_line,
    tracking_error,
)

__all__ = ["plot_plan"]


def plot_plan(
    scenario: Scenario,
    trajectory: Trajectory,
    metrics: Optional[Metrics],
    path,
    *,
    title: Optional[str] = None,
    extra_trajectories: Sequence[tuple[str, Trajectory]] = (),
) -> Path:
    """Write a PNG of a pursuer trajectory against target and obstacles.

    Left: the x-y plane (equal aspect) with the pursuer's path (magenta), the
    target's true path (dashed) with start (circle) and end (star) markers
    and the interception ball at ``t_end``, each obstacle's path and, at its
    time of closest approach, a dashed circle of radius ``margin``, a filled
    circle of its own radius, and the pursuer's position at that time.
    Right, against time: speed ``v`` with the ``v_max`` line; tracking error
    ``|p - p_tar|``; instantaneous ``v^2`` and the cumulative
    ``integral v^2 dt``.

    Parameters
    ----------
    scenario : Scenario
    trajectory : Trajectory
        The main trajectory (arrays of shape (n,): s, m, m, m/s, rad).
    metrics : Metrics or None
        Its metrics; computed with :func:`compute_metrics` when None.
    path : str or Path
        Output PNG file; parent directories are created.
    title : str, optional
        Figure title (default: the scenario name and the key metrics).
    extra_trajectories : sequence of (label, Trajectory)
        Drawn thin (e.g. successive plans, or another method's plan).

    Returns
    -------
    Path
        ``path``.
    """
    path = output_path(path)
    traj = trajectory
    if metrics is None:
        metrics = compute_metrics(traj, scenario)
    extras = list(extra_trajectories)

    fig, ax_xy, (ax_v, ax_e, ax_c) = figure_with_panels(3)
    _draw_plane(ax_xy, scenario, traj, metrics, extras)
    _draw_speed(ax_v, scenario, traj, extras)
    _draw_tracking_error(ax_e, scenario, traj, extras)
    _draw_control_effort(ax_c, traj)
    for ax in (ax_v, ax_e, ax_c):
        ax.grid(True, alpha=0.3)

    fig.suptitle(_default_title(scenario, metrics) if title is None else title, fontsize=10)
    return save_png(fig, path)


def _draw_plane(ax, scenario: Scenario, traj: Trajectory, metrics: Metrics, extras: list) -> None:
    """The x-y panel: obstacles at closest approach, target, extra and main paths."""
    t_lo = min([traj.t[0]] + [tr.t[0] for _, tr in extras])
    t_hi = max([traj.t[-1]] + [tr.t[-1] for _, tr in extras])
    tt = np.linspace(t_lo, t_hi, 600)
    for j, obs in enumerate(scenario.obstacles):
        _draw_closest_approach(ax, obs, obstacle_colour(j), tt, traj, metrics)

    pt = scenario.target.motion.position(np.linspace(traj.t[0], traj.t[-1], 600))
    draw_target_path(ax, pt, start_ms=6)
    ax.plot(pt[-1, 0], pt[-1, 1], "*", color=TARGET, ms=12)
    draw_intercept_ball(ax, pt[-1], scenario.mission.intercept_radius)

    for j, (label, tr) in enumerate(extras):
        ax.plot(tr.x, tr.y, color=extra_colour(j), lw=0.7, alpha=0.8, label=label)
    draw_pursuer_path(ax, traj, label="pursuer", end_ms=11)
    label_plane(ax, adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def _draw_closest_approach(
    ax, obs, col: str, tt: np.ndarray, traj: Trajectory, metrics: Metrics
) -> None:
    """An obstacle's path and, at its closest approach, it, the pursuer and the msm."""
    draw_obstacle_path(ax, obs, tt, col, lw=1.0, alpha=0.7)
    t_ca = metrics.closest_approach.get(obs.name)
    if t_ca is None:
        return
    q = obs.motion.position(np.array([t_ca]))[0]
    s = traj.sample(np.array([t_ca]))
    pp = np.array([s["x"][0], s["y"][0]])
    draw_obstacle_at(
        ax, obs, q, col, violated=obs.name in metrics.margin_violations, lw=1.2, alpha=0.6, t=t_ca
    )
    ax.plot([q[0], pp[0]], [q[1], pp[1]], ":", color=col, lw=1.0)
    ax.plot(pp[0], pp[1], "o", mfc="white", mec=PURSUER, ms=6)
    d = metrics.msm.get(obs.name, float("nan"))
    ax.annotate(
        f"{obs.name}: msm {d:.3f} m (d={obs.margin:g}) @ t={t_ca:.2f} s",
        q,
        xytext=(6, -12),
        textcoords="offset points",
        fontsize=8,
        color=col,
    )


def _draw_speed(ax, scenario: Scenario, traj: Trajectory, extras: list) -> None:
    """Speed ``v`` of every trajectory, with the ``v_max`` line."""
    for j, (label, tr) in enumerate(extras):
        speed_line(ax, tr, color=extra_colour(j), lw=0.7, alpha=0.8)
    speed_line(ax, traj, color=PURSUER, lw=1.6, label="v")
    ax.axhline(scenario.pursuer.v_max, color="k", ls="--", lw=1.0, label="v_max")
    ax.set_ylabel("v [m/s]")
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="lower right", fontsize=8)


def _draw_tracking_error(ax, scenario: Scenario, traj: Trajectory, extras: list) -> None:
    """``|p - p_tar|`` of every trajectory, with the interception radius."""
    for j, (label, tr) in enumerate(extras):
        g, e = tracking_error(scenario, tr)
        ax.plot(g, e, color=extra_colour(j), lw=0.7, alpha=0.8)
    g, e = tracking_error(scenario, traj)
    ax.plot(g, e, color=PURSUER, lw=1.6)
    ax.axhline(scenario.mission.intercept_radius, color="k", ls=":", lw=0.8)
    ax.set_ylabel("|p - p_tar| [m]")


def _draw_control_effort(ax, traj: Trajectory) -> None:
    """Instantaneous ``v^2`` and, on a twin axis, the cumulative ``integral v^2 dt``."""
    g = dense_grid(traj)
    v = traj.sample(g)["v"]
    v2 = v * v
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (v2[1:] + v2[:-1]) * np.diff(g))])
    if traj.piecewise_constant_controls:  # exact for held controls
        dt = np.diff(traj.t)
        cum_nodes = np.concatenate([[0.0], np.cumsum(traj.v[:-1] ** 2 * dt)])
        cum = np.interp(g, traj.t, cum_nodes)
    ax.plot(g, v2, color=PURSUER, lw=1.2, label="v^2")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("v^2 [m^2/s^2]")
    ax.set_xlabel("t [s]")
    ax2 = ax.twinx()
    ax2.plot(g, cum, color="k", lw=1.0, ls="--", label="cumulative integral v^2 dt")
    ax2.set_ylabel("integral v^2 dt [m^2/s]")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="lower right", fontsize=7)


def _default_title(scenario: Scenario, metrics: Metrics) -> str:
    """The scenario name, the key metrics, the outcome and any violated margins."""
    status = "intercepted" if metrics.intercepted else "MISSED"
    viol = (
        f", violations: {', '.join(metrics.margin_violations)}" if metrics.margin_violations else ""
    )
    return (
        f"{scenario.name}: rmste {metrics.rmste:.3f} m, ce {metrics.ce:.3f} m^2/s, "
        f"pv {metrics.pv:.3f} m/s, final miss {metrics.final_miss:.3f} m ({status}){viol}"
    )
