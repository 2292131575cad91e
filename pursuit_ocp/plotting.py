"""Figures of plans and executed trajectories (in the spirit of the paper's Fig. 4).

This is the only module of :mod:`pursuit_ocp` that uses matplotlib, and it
imports it lazily inside the functions, drawing on a bare
:class:`matplotlib.figure.Figure` with the Agg canvas: no pyplot state and no
global backend switch, so importing the package never needs a display.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .config import Scenario
from .metrics import Metrics, compute_metrics, dense_time_grid
from .solution import Trajectory

__all__ = ["plot_plan"]

_PURSUER = "#d000d0"      # magenta
_TARGET = "0.25"
_OBSTACLE_COLOURS = ("#1f77b4", "#2ca02c", "#ff7f0e", "#8c564b", "#17becf", "#bcbd22", "#7f7f7f")
_EXTRA_COLOURS = ("#9467bd", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#8c564b")


def _dense(traj: Trajectory, n_min: int = 400) -> np.ndarray:
    grid = dense_time_grid(traj.t, samples_per_interval=4, dense_dt=0.02, max_points=20_000)
    if grid.size < n_min:
        grid = np.union1d(grid, np.linspace(traj.t[0], traj.t[-1], n_min))
    return grid


def _speed_line(ax, traj: Trajectory, **kw):
    if traj.piecewise_constant_controls:
        ax.step(traj.t, traj.v, where="post", **kw)
    else:
        ax.plot(traj.t, traj.v, **kw)


def plot_plan(scenario: Scenario, trajectory: Trajectory, metrics: Optional[Metrics],
              path, *, title: Optional[str] = None,
              extra_trajectories: Sequence[tuple[str, Trajectory]] = ()) -> Path:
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
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    traj = trajectory
    if metrics is None:
        metrics = compute_metrics(traj, scenario)
    extras = list(extra_trajectories)

    fig = Figure(figsize=(13.0, 7.5), dpi=110, layout="constrained")
    gs = fig.add_gridspec(3, 2, width_ratios=(1.45, 1.0))
    ax_xy = fig.add_subplot(gs[:, 0])
    ax_v = fig.add_subplot(gs[0, 1])
    ax_e = fig.add_subplot(gs[1, 1], sharex=ax_v)
    ax_c = fig.add_subplot(gs[2, 1], sharex=ax_v)

    t_lo = min([traj.t[0]] + [tr.t[0] for _, tr in extras])
    t_hi = max([traj.t[-1]] + [tr.t[-1] for _, tr in extras])
    tt = np.linspace(t_lo, t_hi, 600)

    # --- x-y panel -------------------------------------------------------
    for j, obs in enumerate(scenario.obstacles):
        col = _OBSTACLE_COLOURS[j % len(_OBSTACLE_COLOURS)]
        po = obs.motion.position(tt)
        ax_xy.plot(po[:, 0], po[:, 1], color=col, lw=1.0, alpha=0.7)
        ax_xy.plot(po[0, 0], po[0, 1], "o", color=col, ms=4)
        t_ca = metrics.closest_approach.get(obs.name)
        if t_ca is None:
            continue
        q = obs.motion.position(np.array([t_ca]))[0]
        s = traj.sample(np.array([t_ca]))
        pp = np.array([s["x"][0], s["y"][0]])
        violated = obs.name in metrics.margin_violations
        ax_xy.add_patch(Circle(q, obs.margin, fill=False, ls="--", lw=1.2,
                               color="red" if violated else col))
        ax_xy.add_patch(Circle(q, obs.radius, color=col, alpha=0.6))
        ax_xy.plot([q[0], pp[0]], [q[1], pp[1]], ":", color=col, lw=1.0)
        ax_xy.plot(pp[0], pp[1], "o", mfc="white", mec=_PURSUER, ms=6)
        d = metrics.msm.get(obs.name, float("nan"))
        ax_xy.annotate(f"{obs.name}: msm {d:.3f} m (d={obs.margin:g}) @ t={t_ca:.2f} s",
                       q, xytext=(6, -12), textcoords="offset points", fontsize=8, color=col)

    pt = scenario.target.motion.position(np.linspace(traj.t[0], traj.t[-1], 600))
    ax_xy.plot(pt[:, 0], pt[:, 1], "--", color=_TARGET, lw=1.3, label="target")
    ax_xy.plot(pt[0, 0], pt[0, 1], "o", color=_TARGET, ms=6)
    ax_xy.plot(pt[-1, 0], pt[-1, 1], "*", color=_TARGET, ms=12)
    ax_xy.add_patch(Circle(pt[-1], scenario.mission.intercept_radius, fill=False,
                           color=_TARGET, lw=0.8, ls=":"))

    for j, (label, tr) in enumerate(extras):
        col = _EXTRA_COLOURS[j % len(_EXTRA_COLOURS)]
        ax_xy.plot(tr.x, tr.y, color=col, lw=0.7, alpha=0.8, label=label)
    ax_xy.plot(traj.x, traj.y, color=_PURSUER, lw=2.0, label="pursuer")
    ax_xy.plot(traj.x[0], traj.y[0], "s", color=_PURSUER, ms=6)
    ax_xy.plot(traj.x[-1], traj.y[-1], "*", color=_PURSUER, ms=11)
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.grid(True, alpha=0.3)
    ax_xy.legend(loc="best", fontsize=8)

    # --- velocity --------------------------------------------------------
    for j, (label, tr) in enumerate(extras):
        _speed_line(ax_v, tr, color=_EXTRA_COLOURS[j % len(_EXTRA_COLOURS)], lw=0.7, alpha=0.8)
    _speed_line(ax_v, traj, color=_PURSUER, lw=1.6, label="v")
    ax_v.axhline(scenario.pursuer.v_max, color="k", ls="--", lw=1.0, label="v_max")
    ax_v.set_ylabel("v [m/s]")
    ax_v.set_ylim(bottom=0.0)
    ax_v.legend(loc="lower right", fontsize=8)

    # --- tracking error --------------------------------------------------
    def err(tr):
        g = _dense(tr)
        s = tr.sample(g)
        ptar = scenario.target.motion.position(g)
        return g, np.hypot(s["x"] - ptar[:, 0], s["y"] - ptar[:, 1])

    for j, (label, tr) in enumerate(extras):
        g, e = err(tr)
        ax_e.plot(g, e, color=_EXTRA_COLOURS[j % len(_EXTRA_COLOURS)], lw=0.7, alpha=0.8)
    g, e = err(traj)
    ax_e.plot(g, e, color=_PURSUER, lw=1.6)
    ax_e.axhline(scenario.mission.intercept_radius, color="k", ls=":", lw=0.8)
    ax_e.set_ylabel("|p - p_tar| [m]")

    # --- control effort --------------------------------------------------
    g = _dense(traj)
    v = traj.sample(g)["v"]
    v2 = v * v
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (v2[1:] + v2[:-1]) * np.diff(g))])
    if traj.piecewise_constant_controls:    # exact for held controls
        dt = np.diff(traj.t)
        cum_nodes = np.concatenate([[0.0], np.cumsum(traj.v[:-1] ** 2 * dt)])
        cum = np.interp(g, traj.t, cum_nodes)
    ax_c.plot(g, v2, color=_PURSUER, lw=1.2, label="v^2")
    ax_c.set_ylim(bottom=0.0)
    ax_c.set_ylabel("v^2 [m^2/s^2]")
    ax_c.set_xlabel("t [s]")
    ax_c2 = ax_c.twinx()
    ax_c2.plot(g, cum, color="k", lw=1.0, ls="--", label="cumulative integral v^2 dt")
    ax_c2.set_ylabel("integral v^2 dt [m^2/s]")
    h1, l1 = ax_c.get_legend_handles_labels()
    h2, l2 = ax_c2.get_legend_handles_labels()
    ax_c.legend(h1 + h2, l1 + l2, loc="lower right", fontsize=7)
    for ax in (ax_v, ax_e, ax_c):
        ax.grid(True, alpha=0.3)

    if title is None:
        status = "intercepted" if metrics.intercepted else "MISSED"
        viol = f", violations: {', '.join(metrics.margin_violations)}" if metrics.margin_violations else ""
        title = (f"{scenario.name}: rmste {metrics.rmste:.3f} m, ce {metrics.ce:.3f} m^2/s, "
                 f"pv {metrics.pv:.3f} m/s, final miss {metrics.final_miss:.3f} m ({status}){viol}")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, format="png")
    return path
