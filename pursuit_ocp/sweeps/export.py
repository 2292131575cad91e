"""The tables of a sweep read out of its store: flat rows, the CSV export, the Pareto front.

:func:`sweep_rows` makes one flat row per point of a sweep from a
:class:`~pursuit_ocp.sweeps.store.ResultStore` (opened read-only, no lock), with
the columns of :func:`metric_columns` after the sweep's keys; :func:`write_csv`
writes them as CSV, and :func:`pareto_front` picks the RMSTE-CE Pareto front of
the points that kept every margin.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Iterable, TypeVar

from ..errors import StoreError
from .spec import Sweep
from .store import PathLike, ResultStore

__all__ = ["sweep_rows", "write_csv", "metric_columns", "pareto_front"]

_Row = TypeVar("_Row", bound=Mapping[str, Any])  # a row of sweep_rows (or any mapping like it)


def metric_columns(obstacle_names: Iterable[str]) -> list[str]:
    """The metric columns of :func:`sweep_rows` after the sweep's keys."""
    return (
        ["rmste", "ce", "pv"]
        + [f"msm_{n}" for n in obstacle_names]
        + [
            "final_miss",
            "intercepted",
            "kept_margins",
            "outcome",
            "solve_time_s",
            "wall_time_s",
            "status",
            "attempts",
        ]
    )


def sweep_rows(sweep: Sweep, store: PathLike) -> list[dict[str, Any]]:
    """One flat row per point of ``sweep``, in sweep order: the point's value of every
    sweep key (named as in the sweep file), then :func:`metric_columns` (None where a
    point has no result yet).

    Parameters
    ----------
    sweep : Sweep
    store : str or Path
        A store the sweep ran into (opened read-only; no lock is taken).

    Returns
    -------
    list of dict
    """
    if not Path(store).is_file():
        raise StoreError(store, "", "no such file")
    with ResultStore(store, lock=False) as db:
        found = db.rows(p.key for p in sweep.points)
    names = sweep.obstacle_names
    out: list[dict[str, Any]] = []
    for point in sweep.points:
        row = dict(point.params)
        rec = found.get(point.key, {})
        m = rec.get("metrics") or {}
        msm = m.get("msm") or {}
        row.update(rmste=m.get("rmste"), ce=m.get("ce"), pv=m.get("pv"))
        row.update({f"msm_{n}": msm.get(n) for n in names})
        done = rec.get("status") == "done" and bool(m)
        row.update(
            final_miss=m.get("final_miss"),
            intercepted=m.get("intercepted"),
            kept_margins=(not m.get("margin_violations")) if done else None,
            outcome=rec.get("outcome"),
            solve_time_s=rec.get("solve_time_s"),
            wall_time_s=rec.get("wall_time_s"),
            status=rec.get("status", "pending"),
            attempts=rec.get("attempts", 0),
        )
        out.append(row)
    return out


def write_csv(sweep: Sweep, store: PathLike, path: PathLike) -> Path:
    """Export :func:`sweep_rows` as CSV: a column per sweep key (named exactly as in the
    sweep file) and per metric; list values as JSON, missing values empty.

    Parameters
    ----------
    sweep : Sweep
    store : str or Path
        A store the sweep ran into (opened read-only; no lock is taken).
    path : str or Path
        The CSV file (overwritten).

    Returns
    -------
    Path
    """
    columns = list(sweep.keys) + metric_columns(sweep.obstacle_names)
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in sweep_rows(sweep, store):
            writer.writerow(
                [
                    ""
                    if row[c] is None
                    else json.dumps(row[c])
                    if isinstance(row[c], (list, dict))
                    else row[c]
                    for c in columns
                ]
            )
    return path


def pareto_front(rows: Iterable[_Row]) -> list[_Row]:
    """The points no other point beats on both RMSTE and CE, among those that kept every
    margin (``kept_margins``), by increasing RMSTE.

    Parameters
    ----------
    rows : iterable of dict
        From :func:`sweep_rows`.

    Returns
    -------
    list of dict
    """
    kept = sorted(
        (
            r
            for r in rows
            if r.get("kept_margins") and r.get("rmste") is not None and r.get("ce") is not None
        ),
        key=lambda r: (r["rmste"], r["ce"]),
    )
    front: list[_Row] = []
    best_ce = math.inf
    for row in kept:
        if row["ce"] < best_ce:
            front.append(row)
            best_ce = row["ce"]
    return front
