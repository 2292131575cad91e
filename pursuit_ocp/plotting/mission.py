"""Figures of a closed-loop mission: the paper's Fig. 8, and an animated replay."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Optional, Union

import numpy as np

from ..scenario.config import Obstacle, Scenario
from .drawing import (
    PURSUER,
    TARGET,
    draw_intercept_ball,
    draw_obstacle_at,
    draw_obstacle_path,
    draw_pursuer_path,
    draw_target_path,
    figure_with_panels,
    label_plane,
    obstacle_colour,
    output_path,
    save_png,
    tracking_error,
)

if TYPE_CHECKING:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon
    from matplotlib.text import Text

__all__ = ["plot_mission", "animate_mission"]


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
        From :func:`pursuit_ocp.mission.loop.run_mission`.
    path : str or Path
        Output PNG file; parent directories are created.
    title : str, optional

    Returns
    -------
    Path
    """
    path = output_path(path)
    ex = mission.executed
    fig, ax_xy, (ax_e, ax_v) = figure_with_panels(2)
    tt = np.linspace(ex.t[0], ex.t[-1], 600)
    _draw_plane(ax_xy, scenario, mission, tt)
    _draw_tracking_error(ax_e, scenario, mission)
    _draw_speeds(ax_v, scenario, mission, tt)
    for ax in (ax_e, ax_v):
        ax.grid(True, alpha=0.3)
    fig.suptitle(_default_title(scenario, mission) if title is None else title, fontsize=10)
    return save_png(fig, path)


def _draw_plane(ax, scenario: Scenario, mission, tt: np.ndarray) -> None:
    """The x-y panel: successive plans, obstacles, target, executed path, fallbacks."""
    from matplotlib import colormaps

    ex, metrics = mission.executed, mission.metrics
    cmap = colormaps["viridis"]
    n = max(len(mission.plans), 1)
    for k, p in enumerate(mission.plans):
        tr = p.trajectory
        ax.plot(
            tr.x,
            tr.y,
            color=cmap(0.15 + 0.75 * k / n),
            lw=0.7,
            alpha=0.75,
            label="successive plans" if k == 0 else None,
        )
    for j, obs in enumerate(scenario.obstacles):
        col = obstacle_colour(j)
        draw_obstacle_path(ax, obs, tt, col, lw=1.2, label=obs.name)
        t_ca = metrics.closest_approach.get(obs.name)
        if t_ca is not None:
            q = obs.motion.position(np.array([t_ca]))[0]
            draw_obstacle_at(
                ax,
                obs,
                q,
                col,
                violated=obs.name in metrics.margin_violations,
                lw=1.0,
                alpha=0.5,
                t=t_ca,
            )
            ax.annotate(
                f"msm {metrics.msm[obs.name]:.2f} m @ {t_ca:.1f} s",
                q,
                xytext=(6, -12),
                textcoords="offset points",
                fontsize=7,
                color=col,
            )
    pt = scenario.target.motion.position(tt)
    draw_target_path(ax, pt, start_ms=6)
    draw_intercept_ball(ax, pt[-1], scenario.mission.intercept_radius)
    draw_pursuer_path(ax, ex, label="pursuer (executed)", end_ms=12)
    for r in mission.replans:
        if r["fallback"]:
            s = ex.sample(np.array([r["t"]]))
            ax.plot(s["x"], s["y"], "x", color="red", ms=8, mew=2)
    # Frame the executed path, target and obstacles; early plans aimed at far-off
    # predictions are clipped rather than allowed to dwarf the scene.
    scene = np.vstack([ex.positions, pt] + [o.motion.position(tt) for o in scenario.obstacles])
    lo, hi = scene.min(axis=0), scene.max(axis=0)
    pad = 0.1 * float(np.max(hi - lo)) + 0.3
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    label_plane(ax, adjustable="box")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def _draw_tracking_error(ax, scenario: Scenario, mission) -> None:
    """Executed ``|p - p_tar|`` with replan times as ticks (fallbacks red)."""
    g, e = tracking_error(scenario, mission.executed)
    ax.plot(g, e, color=PURSUER, lw=1.5)
    ax.axhline(scenario.mission.intercept_radius, color="k", ls=":", lw=0.8)
    for r in mission.replans:
        ax.axvline(r["t"], color="red" if r["fallback"] else "0.7", lw=0.6, zorder=0)
    ax.set_ylabel("tracking error |p - p_tar| [m]")
    ax.set_ylim(bottom=0.0)


def _object_speed(law, t: np.ndarray) -> np.ndarray:
    """Speed of a motion law, m/s."""
    return np.hypot(*law.velocity_at(t, dt=1e-4).T)


def _draw_speeds(ax, scenario: Scenario, mission, tt: np.ndarray) -> None:
    """Speeds of pursuer (executed, commanded), target and obstacles; per-replan ``v_max``."""
    ex = mission.executed
    ax.plot(ex.t, ex.v, color=PURSUER, lw=1.6, label="pursuer")
    if len(mission.commands):
        ax.step(
            mission.commands[:, 0],
            mission.commands[:, 1],
            where="post",
            color=PURSUER,
            lw=0.6,
            alpha=0.5,
            label="command",
        )
    ax.plot(
        tt, _object_speed(scenario.target.motion, tt), "--", color=TARGET, lw=1.2, label="target"
    )
    for j, obs in enumerate(scenario.obstacles):
        ax.plot(tt, _object_speed(obs.motion, tt), color=obstacle_colour(j), lw=1.0, label=obs.name)
    bars = [(r["t"], r["v_max"]) for r in mission.replans if "v_max" in r]
    if bars:
        tb, vb = zip(*bars)
        ax.step(
            list(tb) + [ex.t[-1]],
            list(vb) + [vb[-1]],
            where="post",
            color="k",
            ls="--",
            lw=0.9,
            label="v_max (per replan)",
        )
    ax.set_ylabel("speed [m/s]")
    ax.set_xlabel("t [s]")
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="best", fontsize=7)


def _default_title(scenario: Scenario, mission) -> str:
    """Outcome, replans and fallbacks, and the key metrics of the executed path."""
    ex, metrics = mission.executed, mission.metrics
    n_fb = sum(r["fallback"] for r in mission.replans)
    return (
        f"{scenario.name}: {mission.outcome}; {len(mission.replans)} replans "
        f"({n_fb} fallbacks); rmste {metrics.rmste:.3f} m, ce {metrics.ce:.3f} "
        f"m^2/s, final miss {metrics.final_miss:.3f} m at t = {ex.t[-1]:.2f} s"
    )


# ---------------------------------------------------------------------------
# animated replay


@dataclass
class _ReplayArtists:
    """The artists a replay frame moves."""

    trail: Line2D
    plan_line: Line2D
    pursuer: Line2D
    target: Line2D
    measurements: Line2D
    # (obstacle, margin circle, body: a circle, or a shaped obstacle's polygon)
    obstacles: list[tuple[Obstacle, Circle, Union[Circle, Polygon]]]
    label: Text


def animate_mission(
    scenario: Scenario, mission, path, *, fps: int = 10, max_frames: int = 200
) -> Path:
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

    path = output_path(path)
    ex = mission.executed
    n_frames = int(min(max_frames, max(2, round((ex.t[-1] - ex.t[0]) * fps) + 1)))
    times = np.linspace(ex.t[0], ex.t[-1], n_frames)
    fig, artists = _replay_figure(scenario, mission)
    all_meas = [
        (t, p) for times_, pos in mission.measurements.values() for t, p in zip(times_, pos)
    ]
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=fig.dpi):  # one draw per frame
        for k in range(n_frames):
            _show_frame(artists, scenario, mission, all_meas, times[k])
            writer.grab_frame()
    return path


def _replay_figure(scenario: Scenario, mission):
    """The replay's figure, framed on the whole scene, and its (empty) moving artists."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon

    ex = mission.executed
    fig = Figure(figsize=(6.4, 6.0), dpi=80)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    tt = np.linspace(ex.t[0], ex.t[-1], 400)
    pts = [scenario.target.motion.position(tt)] + [
        o.motion.position(tt) for o in scenario.obstacles
    ]
    allp = np.vstack(pts + [ex.positions])
    lo, hi = allp.min(axis=0) - 0.6, allp.max(axis=0) + 0.6
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.plot(pts[0][:, 0], pts[0][:, 1], "--", color=TARGET, lw=0.8, alpha=0.5)
    (trail,) = ax.plot([], [], color=PURSUER, lw=2.0)
    (plan_line,) = ax.plot([], [], color="#9467bd", lw=0.8)
    (me,) = ax.plot([], [], "o", color=PURSUER, ms=8)
    (tgt,) = ax.plot([], [], "*", color=TARGET, ms=12)
    (meas,) = ax.plot([], [], ".", color="0.5", ms=3)
    circles = []
    for j, obs in enumerate(scenario.obstacles):
        col = obstacle_colour(j)
        margin = Circle((0, 0), obs.margin, fill=False, ls="--", color=col)
        ax.add_patch(margin)
        body = (
            Circle((0, 0), max(obs.radius, 0.03), color=col, alpha=0.6)
            if obs.shape is None
            else Polygon(obs.shape.outline, color=col, alpha=0.6)
        )
        ax.add_patch(body)
        circles.append((obs, margin, body))
    label = ax.set_title("")
    return fig, _ReplayArtists(trail, plan_line, me, tgt, meas, circles, label)


def _plan_in_force(mission, t: float):
    """The adopted plan that the robot was following at time ``t`` (or None)."""
    current = None
    for p in mission.plans:
        if p.trajectory.t[0] <= t + 1e-9:
            current = p
    return current


def _show_frame(
    artists: _ReplayArtists, scenario: Scenario, mission, all_meas: list, t: float
) -> None:
    """Move the replay's artists to time ``t`` (s)."""
    from matplotlib.patches import Circle

    ex = mission.executed
    upto = ex.t <= t + 1e-9
    artists.trail.set_data(ex.x[upto], ex.y[upto])
    s = ex.sample(np.array([t]))
    artists.pursuer.set_data(s["x"], s["y"])
    p = scenario.target.motion.position(np.array([t]))[0]
    artists.target.set_data([p[0]], [p[1]])
    plan = _plan_in_force(mission, t)
    if plan is not None:
        artists.plan_line.set_data(plan.trajectory.x, plan.trajectory.y)
    seen = [q for tq, q in all_meas if tq <= t]
    if seen:
        arr = np.array(seen)
        artists.measurements.set_data(arr[:, 0], arr[:, 1])
    for obs, margin, body in artists.obstacles:
        q = obs.motion.position(np.array([t]))[0]
        margin.center = (q[0], q[1])
        if isinstance(body, Circle):
            body.center = (q[0], q[1])
        elif obs.shape is not None:  # the true shape, posed at t
            body.set_xy(obs.shape.world_outline(obs.body_motion, [t])[0])
    artists.label.set_text(f"{scenario.name}  t = {t:5.2f} s")
