"""Figures of a weight sweep: the paper's Fig. 3 guideline, and the RMSTE-CE Pareto plot."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np

from ..model.solution import FloatArray
from ..sweeps.export import pareto_front
from .drawing import obstacle_colour, output_path, save_png

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_sweep_guideline", "plot_pareto"]

#: The metrics every guideline shows (rows), with their axis labels.
SWEEP_METRICS = {"rmste": "RMSTE [m]", "ce": "CE [m^2/s]", "pv": "PV [m/s]"}

PathLike = Union[str, Path]
#: A row of :func:`pursuit_ocp.sweeps.export.sweep_rows`.
Row = Mapping[str, Any]


def _numeric_keys(rows: Sequence[Row], keys: Sequence[str]) -> list[str]:
    """Sweep keys whose values are all real numbers (taking more than one value)."""

    def real(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    return [k for k in keys if all(real(r[k]) for r in rows) and len({r[k] for r in rows}) > 1]


def _grouped(x: FloatArray, y: FloatArray, max_levels: int = 12, bins: int = 8) -> FloatArray:
    """(level, mean, min, max) of y per distinct x, or per equal-count x bin when x takes
    more than ``max_levels`` values (random sweeps)."""
    levels = np.unique(x)
    if levels.size <= max_levels:
        groups = [(lv, y[x == lv]) for lv in levels]
    else:
        edges = np.quantile(x, np.linspace(0, 1, bins + 1))
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        groups = [
            (float(np.mean(x[idx == b])), y[idx == b]) for b in range(bins) if np.any(idx == b)
        ]
    return np.array([(lv, g.mean(), g.min(), g.max()) for lv, g in groups]).reshape(-1, 4)


def plot_sweep_guideline(
    rows: Sequence[Row],
    keys: Sequence[str],
    path: PathLike,
    *,
    by: Optional[str] = None,
    title: Optional[str] = None,
) -> Path:
    """Write the paper's Fig. 3 guideline of a sweep: each metric against each swept key.

    One panel per (metric, numeric sweep key): RMSTE, CE, PV and each obstacle's
    MSM (rows) against the key (columns). Each point is a faint dot (a cross
    when it violated a margin); the line is the mean over the other keys, the
    band their min-max. With ``by``, one line per value of that key instead.

    Parameters
    ----------
    rows : sequence of dict
        From :func:`pursuit_ocp.sweeps.export.sweep_rows`; points not done are skipped.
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

    path = output_path(path)
    done = [r for r in rows if r.get("status") == "done" and r.get("rmste") is not None]
    metrics = dict(SWEEP_METRICS)
    metrics.update(
        {c: f"MSM {c[4:]} [m]" for c in (done[0] if done else {}) if c.startswith("msm_")}
    )
    columns = [k for k in _numeric_keys(done, keys) if k != by] if done else []
    fig = Figure(
        figsize=(3.2 * max(1, len(columns)) + 0.6, 2.3 * len(metrics) + 0.6),
        dpi=100,
        layout="constrained",
    )
    if not columns:
        ax = fig.add_subplot()
        ax.text(0.5, 0.5, "no finished points with a numeric swept key", ha="center")
        ax.set_axis_off()
        return save_png(fig, path)
    axes = fig.subplots(len(metrics), len(columns), squeeze=False, sharex="col")
    lines = sorted({r[by] for r in done}, key=str) if by else [None]
    for j, key in enumerate(columns):
        x_all = np.array([r[key] for r in done], dtype=float)
        for i, (metric, label) in enumerate(metrics.items()):
            ax = axes[i, j]
            _draw_guideline_panel(ax, done, x_all, metric, by, lines)
            if j == 0:
                ax.set_ylabel(label)
            if i == len(metrics) - 1:
                ax.set_xlabel(key)
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(
        f"{title + ': ' if title else ''}metrics against the swept keys "
        "(line: mean over the other keys, band: min-max; x: margin violated)",
        fontsize=10,
    )
    return save_png(fig, path)


def _draw_guideline_panel(
    ax: Axes, done: list[Row], x_all: FloatArray, metric: str, by: Optional[str], lines: list[Any]
) -> None:
    """One metric against one key: points (crosses where a margin was violated), line(s)."""
    from matplotlib.ticker import NullFormatter

    y_all = np.array([np.nan if r[metric] is None else r[metric] for r in done], float)
    kept = np.array([bool(r.get("kept_margins")) for r in done])
    ok = np.isfinite(y_all)
    ax.scatter(x_all[ok & kept], y_all[ok & kept], s=8, color="0.6", alpha=0.5, lw=0)
    ax.scatter(
        x_all[ok & ~kept], y_all[ok & ~kept], s=14, color="#d62728", alpha=0.6, marker="x", lw=0.8
    )
    for k, value in enumerate(lines):
        sel = ok & (np.array([r[by] == value for r in done]) if by else True)
        if not np.any(sel):
            continue
        g = _grouped(x_all[sel], y_all[sel])
        col = obstacle_colour(k)
        ax.plot(
            g[:, 0],
            g[:, 1],
            "o-",
            color=col,
            ms=3,
            lw=1.4,
            label=f"{by} = {value}" if by else "mean",
        )
        if not by:
            ax.fill_between(g[:, 0], g[:, 2], g[:, 3], color=col, alpha=0.15, lw=0)
    if np.all(x_all > 0) and x_all.max() >= 10 * x_all.min():
        ax.set_xscale("log")  # weights spanning decades
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.grid(True, alpha=0.3)


def _short_key(key: str) -> str:
    """``weights.w_d`` -> ``w_d``, ``obstacles.crosser.w_b`` -> ``crosser.w_b``."""
    return key.split(".", 1)[1] if key.count(".") >= 2 else key.split(".")[-1]


def _point_label(row: Row, keys: Sequence[str]) -> str:
    """``w_d=0.3, w_v=1`` of a sweep row: its swept parameters, floats to 3 digits."""
    return ", ".join(
        f"{_short_key(k)}={row[k]:.3g}"
        if isinstance(row[k], float)
        else f"{_short_key(k)}={row[k]}"
        for k in keys
    )


def plot_pareto(
    rows: Sequence[Row], keys: Sequence[str], path: PathLike, *, title: Optional[str] = None
) -> Path:
    """Write the RMSTE-CE scatter of a sweep with the Pareto front of the points that
    kept every margin (see :func:`pursuit_ocp.sweeps.export.pareto_front`).

    Points that violated a margin are red crosses, the others dots (hollow when
    the target was missed); front points are joined and labelled with their
    parameters (at most 12 labels).

    Parameters
    ----------
    rows : sequence of dict
        From :func:`pursuit_ocp.sweeps.export.sweep_rows`.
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

    path = output_path(path)
    done = [
        r
        for r in rows
        if r.get("status") == "done" and r.get("rmste") is not None and r.get("ce") is not None
    ]
    fig = Figure(figsize=(7.5, 5.5), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    _scatter_groups(ax, done)
    _draw_front(ax, pareto_front(done), keys)
    ax.set_xlabel("RMSTE [m]")
    ax.set_ylabel("CE [m^2/s]")
    ax.grid(True, alpha=0.3)
    if done:
        ax.legend(fontsize=8, loc="best")
    ax.set_title(
        f"{title + ': ' if title else ''}RMSTE against CE, {len(done)} points", fontsize=10
    )
    return save_png(fig, path)


def _scatter_groups(ax: "Axes", done: Sequence[Row]) -> None:
    """The points of ``done``: dots (hollow when the target was missed), red crosses
    where a margin was violated."""
    groups: tuple[tuple[str, Callable[[Row], Any], dict[str, Any]], ...] = (
        (
            "kept margins, intercepted",
            lambda r: r["kept_margins"] and r["intercepted"],
            dict(marker="o", color="#1f77b4", s=16),
        ),
        (
            "kept margins, missed",
            lambda r: r["kept_margins"] and not r["intercepted"],
            dict(marker="o", facecolors="none", edgecolors="#1f77b4", s=16),
        ),
        (
            "margin violated",
            lambda r: not r["kept_margins"],
            dict(marker="x", color="#d62728", s=18, lw=0.8),
        ),
    )
    for label, test, style in groups:
        sel = [r for r in done if test(r)]
        if sel:
            ax.scatter(
                [r["rmste"] for r in sel], [r["ce"] for r in sel], label=label, alpha=0.7, **style
            )


def _draw_front(ax: "Axes", front: Sequence[Row], keys: Sequence[str]) -> None:
    """The Pareto front as a step line, labelled with the parameters (at most 12 labels)."""
    if front:
        ax.step(
            [r["rmste"] for r in front],
            [r["ce"] for r in front],
            where="post",
            color="k",
            lw=1.2,
            label=f"Pareto front ({len(front)} points)",
        )
        step = max(1, -(-len(front) // 12))
        for r in front[::step]:
            ax.annotate(
                _point_label(r, keys),
                (r["rmste"], r["ce"]),
                fontsize=6,
                xytext=(4, 4),
                textcoords="offset points",
            )
