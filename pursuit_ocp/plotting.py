"""Figures of plans and executed trajectories (the paper's Fig. 4 and Fig. 8), and replays.

This is the only module of :mod:`pursuit_ocp` that uses matplotlib, and it
imports it lazily inside the functions, drawing on a bare
:class:`matplotlib.figure.Figure` with the Agg canvas: no pyplot state and no
global backend switch, so importing the package never needs a display.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .scenario.config import Scenario
from .evaluation.metrics import Metrics, compute_metrics, dense_time_grid
from .model.solution import Trajectory

__all__ = ["plot_plan", "plot_mission", "animate_mission", "plot_comparison"]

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
        viol = (f", violations: {', '.join(metrics.margin_violations)}"
                if metrics.margin_violations else "")
        title = (f"{scenario.name}: rmste {metrics.rmste:.3f} m, ce {metrics.ce:.3f} m^2/s, "
                 f"pv {metrics.pv:.3f} m/s, final miss {metrics.final_miss:.3f} m ({status}){viol}")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, format="png")
    return path


# ---------------------------------------------------------------------------
# closed loop (paper Fig. 8)

def _plan_in_force(mission, t: float):
    """The adopted plan that the robot was following at time ``t`` (or None)."""
    current = None
    for p in mission.plans:
        if p.trajectory.t[0] <= t + 1e-9:
            current = p
    return current


def _object_speed(law, t: np.ndarray) -> np.ndarray:
    """Speed of a motion law, m/s."""
    return np.hypot(*law.velocity_at(t, dt=1e-4).T)


def plot_mission(scenario: Scenario, mission, path, *, title: Optional[str] = None) -> Path:
    """Write a PNG of a closed-loop mission in the style of the paper's Fig. 8.

    Left: the x-y plane with the executed path (magenta), every adopted plan
    from its replan time on (thin, light to dark in time order; fallbacks
    marked with a red cross where they happened), the target's and obstacles'
    true paths, each obstacle's margin at its closest approach, and the
    interception point. Right, against time: tracking error ``|p - p_tar|``
    of the executed path against the true target (replan times as ticks,
    fallbacks in red); speeds of the pursuer (executed and commanded),
    target and obstacles, with the velocity barrier each replan used.

    Parameters
    ----------
    scenario : Scenario
    mission : MissionResult
        From :func:`pursuit_ocp.controller.run_mission`.
    path : str or Path
        Output PNG file; parent directories are created.
    title : str, optional

    Returns
    -------
    Path
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ex, metrics = mission.executed, mission.metrics
    fig = Figure(figsize=(13.0, 7.5), dpi=110, layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=(1.45, 1.0))
    ax_xy = fig.add_subplot(gs[:, 0])
    ax_e = fig.add_subplot(gs[0, 1])
    ax_v = fig.add_subplot(gs[1, 1], sharex=ax_e)
    tt = np.linspace(ex.t[0], ex.t[-1], 600)

    cmap = colormaps["viridis"]
    n = max(len(mission.plans), 1)
    for k, p in enumerate(mission.plans):
        tr = p.trajectory
        ax_xy.plot(tr.x, tr.y, color=cmap(0.15 + 0.75 * k / n), lw=0.7, alpha=0.75,
                   label="successive plans" if k == 0 else None)
    for j, obs in enumerate(scenario.obstacles):
        col = _OBSTACLE_COLOURS[j % len(_OBSTACLE_COLOURS)]
        po = obs.motion.position(tt)
        ax_xy.plot(po[:, 0], po[:, 1], color=col, lw=1.2, label=obs.name)
        ax_xy.plot(po[0, 0], po[0, 1], "o", color=col, ms=4)
        t_ca = metrics.closest_approach.get(obs.name)
        if t_ca is not None:
            q = obs.motion.position(np.array([t_ca]))[0]
            bad = obs.name in metrics.margin_violations
            ax_xy.add_patch(Circle(q, obs.margin, fill=False, ls="--", lw=1.0,
                                   color="red" if bad else col))
            ax_xy.add_patch(Circle(q, obs.radius, color=col, alpha=0.5))
            ax_xy.annotate(f"msm {metrics.msm[obs.name]:.2f} m @ {t_ca:.1f} s", q,
                           xytext=(6, -12), textcoords="offset points", fontsize=7, color=col)
    pt = scenario.target.motion.position(tt)
    ax_xy.plot(pt[:, 0], pt[:, 1], "--", color=_TARGET, lw=1.3, label="target")
    ax_xy.plot(pt[0, 0], pt[0, 1], "o", color=_TARGET, ms=6)
    ax_xy.add_patch(Circle(pt[-1], scenario.mission.intercept_radius, fill=False,
                           color=_TARGET, lw=0.8, ls=":"))
    ax_xy.plot(ex.x, ex.y, color=_PURSUER, lw=2.0, label="pursuer (executed)")
    ax_xy.plot(ex.x[0], ex.y[0], "s", color=_PURSUER, ms=6)
    ax_xy.plot(ex.x[-1], ex.y[-1], "*", color=_PURSUER, ms=12)
    for r in mission.replans:
        if r["fallback"]:
            s = ex.sample(np.array([r["t"]]))
            ax_xy.plot(s["x"], s["y"], "x", color="red", ms=8, mew=2)
    # Frame the executed path, target and obstacles; early plans aimed at far-off
    # predictions are clipped rather than allowed to dwarf the scene.
    scene = np.vstack([ex.positions, pt] + [o.motion.position(tt) for o in scenario.obstacles])
    lo, hi = scene.min(axis=0), scene.max(axis=0)
    pad = 0.1 * float(np.max(hi - lo)) + 0.3
    ax_xy.set_xlim(lo[0] - pad, hi[0] + pad)
    ax_xy.set_ylim(lo[1] - pad, hi[1] + pad)
    ax_xy.set_aspect("equal", adjustable="box")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.grid(True, alpha=0.3)
    ax_xy.legend(loc="best", fontsize=8)

    g = _dense(ex)
    s = ex.sample(g)
    ptar = scenario.target.motion.position(g)
    ax_e.plot(g, np.hypot(s["x"] - ptar[:, 0], s["y"] - ptar[:, 1]), color=_PURSUER, lw=1.5)
    ax_e.axhline(scenario.mission.intercept_radius, color="k", ls=":", lw=0.8)
    for r in mission.replans:
        ax_e.axvline(r["t"], color="red" if r["fallback"] else "0.7", lw=0.6, zorder=0)
    ax_e.set_ylabel("tracking error |p - p_tar| [m]")
    ax_e.set_ylim(bottom=0.0)

    ax_v.plot(ex.t, ex.v, color=_PURSUER, lw=1.6, label="pursuer")
    if len(mission.commands):
        ax_v.step(mission.commands[:, 0], mission.commands[:, 1], where="post",
                  color=_PURSUER, lw=0.6, alpha=0.5, label="command")
    ax_v.plot(tt, _object_speed(scenario.target.motion, tt), "--", color=_TARGET, lw=1.2,
              label="target")
    for j, obs in enumerate(scenario.obstacles):
        ax_v.plot(tt, _object_speed(obs.motion, tt), color=_OBSTACLE_COLOURS[
            j % len(_OBSTACLE_COLOURS)], lw=1.0, label=obs.name)
    bars = [(r["t"], r["v_max"]) for r in mission.replans if "v_max" in r]
    if bars:
        tb, vb = zip(*bars)
        ax_v.step(list(tb) + [ex.t[-1]], list(vb) + [vb[-1]], where="post", color="k",
                  ls="--", lw=0.9, label="v_max (per replan)")
    ax_v.set_ylabel("speed [m/s]")
    ax_v.set_xlabel("t [s]")
    ax_v.set_ylim(bottom=0.0)
    ax_v.legend(loc="best", fontsize=7)
    for ax in (ax_e, ax_v):
        ax.grid(True, alpha=0.3)

    if title is None:
        n_fb = sum(r["fallback"] for r in mission.replans)
        title = (f"{scenario.name}: {mission.outcome}; {len(mission.replans)} replans "
                 f"({n_fb} fallbacks); rmste {metrics.rmste:.3f} m, ce {metrics.ce:.3f} "
                 f"m^2/s, final miss {metrics.final_miss:.3f} m at t = {ex.t[-1]:.2f} s")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, format="png")
    return path


def animate_mission(scenario: Scenario, mission, path, *, fps: int = 10,
                    max_frames: int = 200) -> Path:
    """Write an animated GIF replaying a closed-loop mission.

    Each frame shows, at one time: the executed path so far (magenta) and the
    pursuer's position, the plan in force then (thin), the target and each
    obstacle at their true positions (obstacles with their margin circles),
    and the camera measurements delivered so far (dots).

    Parameters
    ----------
    scenario : Scenario
    mission : MissionResult
    path : str or Path
        Output GIF (written with matplotlib's PillowWriter).
    fps : int
        Frames per second of the GIF.
    max_frames : int
        Upper bound on the frames (the replay is sped up to fit), >= 2.

    Returns
    -------
    Path
    """
    from matplotlib.animation import PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ex = mission.executed
    n_frames = int(min(max_frames, max(2, round((ex.t[-1] - ex.t[0]) * fps) + 1)))
    times = np.linspace(ex.t[0], ex.t[-1], n_frames)
    fig = Figure(figsize=(6.4, 6.0), dpi=80)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    tt = np.linspace(ex.t[0], ex.t[-1], 400)
    pts = [scenario.target.motion.position(tt)] + [o.motion.position(tt)
                                                   for o in scenario.obstacles]
    allp = np.vstack(pts + [ex.positions])
    lo, hi = allp.min(axis=0) - 0.6, allp.max(axis=0) + 0.6
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.plot(pts[0][:, 0], pts[0][:, 1], "--", color=_TARGET, lw=0.8, alpha=0.5)
    trail, = ax.plot([], [], color=_PURSUER, lw=2.0)
    plan_line, = ax.plot([], [], color="#9467bd", lw=0.8)
    me, = ax.plot([], [], "o", color=_PURSUER, ms=8)
    tgt, = ax.plot([], [], "*", color=_TARGET, ms=12)
    meas, = ax.plot([], [], ".", color="0.5", ms=3)
    circles = []
    for j, obs in enumerate(scenario.obstacles):
        col = _OBSTACLE_COLOURS[j % len(_OBSTACLE_COLOURS)]
        circles.append((obs, ax.add_patch(Circle((0, 0), obs.margin, fill=False, ls="--",
                                                 color=col)),
                        ax.add_patch(Circle((0, 0), max(obs.radius, 0.03), color=col,
                                            alpha=0.6))))
    label = ax.set_title("")
    all_meas = [(t, p) for times_, pos in mission.measurements.values()
                for t, p in zip(times_, pos)]

    def update(k):
        t = times[k]
        upto = ex.t <= t + 1e-9
        trail.set_data(ex.x[upto], ex.y[upto])
        s = ex.sample(np.array([t]))
        me.set_data(s["x"], s["y"])
        p = scenario.target.motion.position(np.array([t]))[0]
        tgt.set_data([p[0]], [p[1]])
        plan = _plan_in_force(mission, t)
        if plan is not None:
            plan_line.set_data(plan.trajectory.x, plan.trajectory.y)
        seen = [q for tq, q in all_meas if tq <= t]
        if seen:
            arr = np.array(seen)
            meas.set_data(arr[:, 0], arr[:, 1])
        for obs, margin, body in circles:
            q = obs.motion.position(np.array([t]))[0]
            margin.center = body.center = (q[0], q[1])
        label.set_text(f"{scenario.name}  t = {t:5.2f} s")

    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=fig.dpi):   # one draw per frame
        for k in range(n_frames):
            update(k)
            writer.grab_frame()
    return path


_METHOD_COLOURS = {"log-barrier": _PURSUER, "apf": "#1f77b4", "deviated-pursuit": "#2ca02c",
                   "rendezvous": "#8c564b", "icqo": "#ff7f0e"}


def plot_comparison(scenario: Scenario, executed, path, *, metrics=None,
                    title: Optional[str] = None) -> Path:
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
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(13.0, 8.0), dpi=110, layout="constrained")
    gs = fig.add_gridspec(3, 2, width_ratios=(1.3, 1.0))
    ax_xy = fig.add_subplot(gs[:, 0])
    ax_e = fig.add_subplot(gs[0, 1])
    ax_c = fig.add_subplot(gs[1, 1], sharex=ax_e)
    ax_w = fig.add_subplot(gs[2, 1], sharex=ax_e)
    t_end = max(float(tr.t[-1]) for tr in executed.values())
    tt = np.linspace(0.0, t_end, 600)
    for j, obs in enumerate(scenario.obstacles):
        col = _OBSTACLE_COLOURS[j % len(_OBSTACLE_COLOURS)]
        po = obs.motion.position(tt)
        ax_xy.plot(po[:, 0], po[:, 1], color="0.5", lw=1.0)
        for q, ls in ((po[0], ":"), (po[-1], "--")):
            ax_xy.add_patch(Circle(q, obs.margin, fill=False, ls=ls, lw=0.8, color="0.4"))
        ax_xy.annotate(obs.name, po[0], xytext=(4, 4), textcoords="offset points", fontsize=7)
    pt = scenario.target.motion.position(tt)
    ax_xy.plot(pt[:, 0], pt[:, 1], "--", color=_TARGET, lw=1.3, label="target")
    ax_xy.plot(pt[0, 0], pt[0, 1], "o", color=_TARGET, ms=5)
    for k, (name, tr) in enumerate(executed.items()):
        col = _METHOD_COLOURS.get(name, _EXTRA_COLOURS[k % len(_EXTRA_COLOURS)])
        label = name
        if metrics is not None and name in metrics:
            label += f" (RMSTE {metrics[name].rmste:.2f} m, CE {metrics[name].ce:.2f})"
        ax_xy.plot(tr.x, tr.y, color=col, lw=1.6, label=label)
        ax_xy.plot(tr.x[-1], tr.y[-1], "*", color=col, ms=9)
        g = _dense(tr)
        s = tr.sample(g)
        q = scenario.target.motion.position(g)
        ax_e.plot(g, np.hypot(s["x"] - q[:, 0], s["y"] - q[:, 1]), color=col, lw=1.3)
        ax_c.plot(tr.t, tr.v ** 2, color=col, lw=1.3)
        omega = np.diff(np.unwrap(tr.theta)) / np.diff(tr.t)
        ax_w.plot(0.5 * (tr.t[1:] + tr.t[:-1]), omega, color=col, lw=1.0)
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.legend(loc="best", fontsize=8)
    ax_e.axhline(scenario.mission.intercept_radius, color="k", ls=":", lw=0.8)
    ax_e.set_ylabel("tracking error [m]")
    ax_c.set_ylabel("CE rate v^2 [m^2/s^2]")
    ax_w.set_ylabel("angular rate [rad/s]")
    ax_w.set_xlabel("t [s]")
    for ax in (ax_xy, ax_e, ax_c, ax_w):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{scenario.name}: methods compared closed loop", fontsize=10)
    fig.savefig(path, format="png")
    return path


# ------------------------------------------------------------- weight sweeps

_SWEEP_METRICS = {"rmste": "RMSTE [m]", "ce": "CE [m^2/s]", "pv": "PV [m/s]"}


def _numeric_keys(rows: Sequence[dict], keys: Sequence[str]) -> list[str]:
    """Sweep keys whose values are all real numbers (taking more than one value)."""
    def real(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    return [k for k in keys if all(real(r[k]) for r in rows) and len({r[k] for r in rows}) > 1]


def _grouped(x: np.ndarray, y: np.ndarray, max_levels: int = 12, bins: int = 8):
    """(level, mean, min, max) of y per distinct x, or per equal-count x bin when x takes
    more than ``max_levels`` values (random sweeps)."""
    levels = np.unique(x)
    if levels.size <= max_levels:
        groups = [(lv, y[x == lv]) for lv in levels]
    else:
        edges = np.quantile(x, np.linspace(0, 1, bins + 1))
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        groups = [(float(np.mean(x[idx == b])), y[idx == b]) for b in range(bins)
                  if np.any(idx == b)]
    return np.array([(lv, g.mean(), g.min(), g.max()) for lv, g in groups]).reshape(-1, 4)


def plot_sweep_guideline(rows: Sequence[dict], keys: Sequence[str], path, *,
                         by: Optional[str] = None, title: Optional[str] = None) -> Path:
    """Write the paper's Fig. 3 guideline of a sweep: each metric against each swept key.

    One panel per (metric, numeric sweep key): RMSTE, CE, PV and each obstacle's
    MSM (rows) against the key (columns). Each point is a faint dot (a cross
    when it violated a margin); the line is the mean over the other keys, the
    band their min-max. With ``by``, one line per value of that key instead.

    Parameters
    ----------
    rows : sequence of dict
        From :func:`pursuit_ocp.sweep_store.sweep_rows`; points not done are skipped.
    keys : sequence of str
        The sweep's keys (non-numeric ones and ``by`` get no column).
    path : str or Path
        PNG file.
    by : str, optional
        A sweep key whose values get separate lines.
    title : str, optional

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    done = [r for r in rows if r.get("status") == "done" and r.get("rmste") is not None]
    metrics = dict(_SWEEP_METRICS)
    metrics.update({c: f"MSM {c[4:]} [m]" for c in (done[0] if done else {})
                    if c.startswith("msm_")})
    columns = [k for k in _numeric_keys(done, keys) if k != by] if done else []
    fig = Figure(figsize=(3.2 * max(1, len(columns)) + 0.6, 2.3 * len(metrics) + 0.6),
                 dpi=100, layout="constrained")
    if not columns:
        ax = fig.add_subplot()
        ax.text(0.5, 0.5, "no finished points with a numeric swept key", ha="center")
        ax.set_axis_off()
        fig.savefig(path, format="png")
        return path
    axes = fig.subplots(len(metrics), len(columns), squeeze=False, sharex="col")
    lines = sorted({r[by] for r in done}, key=str) if by else [None]
    for j, key in enumerate(columns):
        x_all = np.array([r[key] for r in done], dtype=float)
        for i, (metric, label) in enumerate(metrics.items()):
            ax = axes[i, j]
            y_all = np.array([np.nan if r[metric] is None else r[metric] for r in done], float)
            kept = np.array([bool(r.get("kept_margins")) for r in done])
            ok = np.isfinite(y_all)
            ax.scatter(x_all[ok & kept], y_all[ok & kept], s=8, color="0.6", alpha=0.5, lw=0)
            ax.scatter(x_all[ok & ~kept], y_all[ok & ~kept], s=14, color="#d62728", alpha=0.6,
                       marker="x", lw=0.8)
            for k, value in enumerate(lines):
                sel = ok & (np.array([r[by] == value for r in done]) if by else True)
                if not np.any(sel):
                    continue
                g = _grouped(x_all[sel], y_all[sel])
                col = _OBSTACLE_COLOURS[k % len(_OBSTACLE_COLOURS)]
                ax.plot(g[:, 0], g[:, 1], "o-", color=col, ms=3, lw=1.4,
                        label=f"{by} = {value}" if by else "mean")
                if not by:
                    ax.fill_between(g[:, 0], g[:, 2], g[:, 3], color=col, alpha=0.15, lw=0)
            if np.all(x_all > 0) and x_all.max() >= 10 * x_all.min():
                ax.set_xscale("log")     # weights spanning decades
                ax.xaxis.set_minor_formatter(NullFormatter())
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel(label)
            if i == len(metrics) - 1:
                ax.set_xlabel(key)
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{title + ': ' if title else ''}metrics against the swept keys "
                 "(line: mean over the other keys, band: min-max; x: margin violated)",
                 fontsize=10)
    fig.savefig(path, format="png")
    return path


def _short_key(key: str) -> str:
    """``weights.w_d`` -> ``w_d``, ``obstacles.crosser.w_b`` -> ``crosser.w_b``."""
    return key.split(".", 1)[1] if key.count(".") >= 2 else key.split(".")[-1]


def plot_pareto(rows: Sequence[dict], keys: Sequence[str], path, *,
                title: Optional[str] = None) -> Path:
    """Write the RMSTE-CE scatter of a sweep with the Pareto front of the points that
    kept every margin (see :func:`pursuit_ocp.sweep_store.pareto_front`).

    Points that violated a margin are red crosses, the others dots (hollow when
    the target was missed); front points are joined and labelled with their
    parameters (at most 12 labels).

    Parameters
    ----------
    rows : sequence of dict
        From :func:`pursuit_ocp.sweep_store.sweep_rows`.
    keys : sequence of str
        The sweep's keys, for the labels.
    path : str or Path
        PNG file.
    title : str, optional

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure

    from .sweeps.store import pareto_front

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    done = [r for r in rows if r.get("status") == "done" and r.get("rmste") is not None
            and r.get("ce") is not None]
    fig = Figure(figsize=(7.5, 5.5), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    groups = (("kept margins, intercepted", lambda r: r["kept_margins"] and r["intercepted"],
               dict(marker="o", color="#1f77b4", s=16)),
              ("kept margins, missed", lambda r: r["kept_margins"] and not r["intercepted"],
               dict(marker="o", facecolors="none", edgecolors="#1f77b4", s=16)),
              ("margin violated", lambda r: not r["kept_margins"],
               dict(marker="x", color="#d62728", s=18, lw=0.8)))
    for label, test, style in groups:
        sel = [r for r in done if test(r)]
        if sel:
            ax.scatter([r["rmste"] for r in sel], [r["ce"] for r in sel], label=label,
                       alpha=0.7, **style)
    front = pareto_front(done)
    if front:
        ax.step([r["rmste"] for r in front], [r["ce"] for r in front], where="post",
                color="k", lw=1.2, label=f"Pareto front ({len(front)} points)")
        step = max(1, -(-len(front) // 12))
        for r in front[::step]:
            text = ", ".join(f"{_short_key(k)}={r[k]:.3g}" if isinstance(r[k], float)
                             else f"{_short_key(k)}={r[k]}" for k in keys)
            ax.annotate(text, (r["rmste"], r["ce"]), fontsize=6, xytext=(4, 4),
                        textcoords="offset points")
    ax.set_xlabel("RMSTE [m]")
    ax.set_ylabel("CE [m^2/s]")
    ax.grid(True, alpha=0.3)
    if done:
        ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{title + ': ' if title else ''}RMSTE against CE, {len(done)} points",
                 fontsize=10)
    fig.savefig(path, format="png")
    return path


__all__ += ["plot_sweep_guideline", "plot_pareto"]
