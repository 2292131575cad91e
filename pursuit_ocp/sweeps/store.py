"""The SQLite store of a sweep: one row per point, written as each point finishes.

Table ``points`` (one row per :attr:`~pursuit_ocp.sweeps.spec.SweepPoint.key`, the
primary key, so nothing is ever duplicated)::

    key, params (JSON), status ('pending' | 'running' | 'done' | 'failed'), attempts,
    outcome, metrics (JSON: the contract's metrics plus replans/fallbacks in closed loop),
    solve_time_s, build_time_s, wall_time_s, worker, error, created, started, finished

The store runs in WAL mode and commits every state change on its own, so a run
killed at any moment (``kill -9`` included) leaves every finished point in it.
One run at a time holds the store (an advisory lock on ``<store>.lock``, freed
by the kernel when the run dies); so when a run opens the store, any point
still ``running`` belongs to a dead run: it is redone, once (see
:data:`MAX_ATTEMPTS`), then marked ``failed``. Points of other sweeps may
share a store: a point is the same point whenever its parameters and base
scenario are (its key).

The tables read out of a store (rows, CSV, Pareto front) are
:mod:`pursuit_ocp.sweeps.export`.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any, Iterable, Optional, Union

from ..errors import StoreError
from .spec import Sweep

try:  # POSIX; elsewhere runs are not locked
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]  # not on Windows: checked before use

__all__ = ["ResultStore", "MAX_ATTEMPTS"]

PathLike = Union[str, Path]

#: A point interrupted while running is redone until it has been started this often.
MAX_ATTEMPTS = 2
SCHEMA_VERSION = 1
_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS points (
    key TEXT PRIMARY KEY NOT NULL,
    params TEXT NOT NULL,
    status TEXT NOT NULL DEFAULT 'pending'
        CHECK (status IN ('pending', 'running', 'done', 'failed')),
    attempts INTEGER NOT NULL DEFAULT 0,
    outcome TEXT, metrics TEXT,
    solve_time_s REAL, build_time_s REAL, wall_time_s REAL,
    worker TEXT, error TEXT,
    created REAL NOT NULL, started REAL, finished REAL
);
"""


def _clean(value: Any) -> Any:
    """JSON-safe: non-finite floats become None, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


class ResultStore:
    """A sweep store opened for one run (a context manager; holds the run lock).

    Parameters
    ----------
    path : str or Path
        The SQLite file (created when missing).
    lock : bool
        Take the run lock (False for readers such as the CSV export).

    Raises
    ------
    StoreError
        If the file is not a store, or another run holds it.
    """

    def __init__(self, path: PathLike, *, lock: bool = True):
        self.path = Path(path)
        self._lock_file: Optional[IO[str]] = None
        try:
            if lock:
                self._take_lock()
            self.db = sqlite3.connect(str(self.path), timeout=30, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")  # durable against process death
            self.db.executescript(_SCHEMA)
            row = self.db.execute("SELECT value FROM meta WHERE name = 'schema'").fetchone()
            if row is None:
                self.db.execute(
                    "INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),)
                )
            elif row[0] != str(SCHEMA_VERSION):
                raise StoreError(
                    self.path,
                    "",
                    f"store schema version {row[0]}, this "
                    f"version of pursuit-ocp reads {SCHEMA_VERSION}",
                )
        except sqlite3.DatabaseError as exc:
            self.close()
            raise StoreError(self.path, "", f"not a usable sweep store: {exc}") from None
        except BaseException:
            self.close()
            raise

    def _take_lock(self) -> None:
        if fcntl is None:
            return
        lock_path = self.path.with_name(self.path.name + ".lock")
        try:
            self._lock_file = open(lock_path, "a+")
        except OSError as exc:
            raise StoreError(
                self.path, "", f"cannot create the lock file {lock_path}: {exc.strerror or exc}"
            ) from None
        try:
            fcntl.flock(self._lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_file.close()
            self._lock_file = None
            raise StoreError(
                self.path,
                "",
                "in use by another pursuit-sweep run (wait for it, or use another store)",
            ) from None

    def close(self) -> None:
        """Close the database and release the run lock."""
        db = getattr(self, "db", None)
        if db is not None:
            db.close()
            self.db = None  # type: ignore[assignment]  # closed: not to be used again
        if self._lock_file is not None:
            self._lock_file.close()  # releases the flock
            self._lock_file = None

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- writing ----------------------------------------------------------------
    def add(self, sweep: Sweep) -> None:
        """Insert the sweep's points that are not in the store yet (as ``pending``)."""
        now = time.time()
        rows = [(p.key, json.dumps(dict(p.params), default=str), now) for p in sweep.points]
        with self.db:
            self.db.execute("BEGIN IMMEDIATE")
            self.db.executemany(
                "INSERT OR IGNORE INTO points (key, params, created) VALUES (?, ?, ?)", rows
            )

    def recover(self, *, retry_failed: bool = False) -> tuple[int, int]:
        """Points left ``running`` by a dead run: :meth:`release` them.

        Parameters
        ----------
        retry_failed : bool
            Also make ``failed`` points ``pending`` again (one more attempt).

        Returns
        -------
        redone, given_up : int
        """
        running = [k for (k,) in self.db.execute("SELECT key FROM points WHERE status = 'running'")]
        redone = self.release(running, "interrupted while running")
        if retry_failed:
            self.db.execute(
                "UPDATE points SET status = 'pending', attempts = MIN(attempts, ?) "
                "WHERE status = 'failed'",
                (MAX_ATTEMPTS - 1,),
            )
        return len(redone), len(running) - len(redone)

    def release(self, keys: Iterable[str], reason: str) -> list[str]:
        """Points handed out whose run was lost (the run or a worker died): ``pending``
        again, unless started :data:`MAX_ATTEMPTS` times already (then ``failed``).

        Returns
        -------
        list of str
            The keys to redo.
        """
        keys = list(keys)
        with self.db:
            self.db.execute("BEGIN IMMEDIATE")
            for key in keys:
                self.db.execute(
                    "UPDATE points SET status = CASE WHEN attempts >= ? THEN 'failed' "
                    "ELSE 'pending' END, error = CASE WHEN attempts >= ? THEN ? || ', ' || "
                    "attempts || ' times' ELSE error END WHERE key = ? AND status = 'running'",
                    (MAX_ATTEMPTS, MAX_ATTEMPTS, reason, key),
                )
            status = dict(
                self.db.execute("SELECT key, status FROM points WHERE status = 'pending'")
            )
        return [k for k in keys if k in status]

    def mark_running(self, key: str, run: str) -> None:
        """The point was handed to a worker (one more attempt); ``run`` names the run."""
        self.db.execute(
            "UPDATE points SET status = 'running', attempts = attempts + 1, "
            "started = ?, worker = ? WHERE key = ?",
            (time.time(), run, key),
        )

    def unmark(self, keys: Iterable[str]) -> None:
        """Points handed out but not run (a clean stop): back to ``pending``, attempt undone."""
        with self.db:
            self.db.execute("BEGIN IMMEDIATE")
            self.db.executemany(
                "UPDATE points SET status = 'pending', attempts = "
                "MAX(attempts - 1, 0) WHERE key = ? AND status = 'running'",
                [(k,) for k in keys],
            )

    def record(self, key: str, result: Mapping[str, Any]) -> None:
        """Write a finished point (``result`` from :func:`~pursuit_ocp.sweeps.worker.run_point`)."""
        self.db.execute(
            "UPDATE points SET status = ?, outcome = ?, metrics = ?, solve_time_s = ?, "
            "build_time_s = ?, wall_time_s = ?, worker = ?, error = ?, finished = ? "
            "WHERE key = ?",
            (
                result["status"],
                result.get("outcome"),
                json.dumps(_clean(result.get("metrics")), allow_nan=False),
                result.get("solve_time_s"),
                result.get("build_time_s"),
                result.get("wall_time_s"),
                result.get("worker"),
                result.get("error"),
                time.time(),
                key,
            ),
        )

    # -- reading ----------------------------------------------------------------
    def statuses(self, keys: Optional[Iterable[str]] = None) -> dict[str, str]:
        """``key -> status`` (of ``keys`` only, when given)."""
        rows = dict(self.db.execute("SELECT key, status FROM points"))
        return rows if keys is None else {k: rows[k] for k in keys if k in rows}

    def rows(self, keys: Iterable[str]) -> dict[str, dict[str, Any]]:
        """``key -> row`` as a dict (``params`` and ``metrics`` decoded)."""
        self.db.row_factory = sqlite3.Row
        try:
            found = {r["key"]: dict(r) for r in self.db.execute("SELECT * FROM points")}
        finally:
            self.db.row_factory = None
        out: dict[str, dict[str, Any]] = {}
        for key in keys:
            if key in found:
                row = found[key]
                row["params"] = json.loads(row["params"])
                row["metrics"] = json.loads(row["metrics"]) if row["metrics"] else None
                out[key] = row
        return out
