"""Running a sweep: the parent hands points to workers and writes every result to the store.

:func:`run_sweep` puts the sweep's points in the store, redoes what a dead run
left unfinished, and hands the pending points to workers
(:mod:`pursuit_ocp.sweeps.backends`: a local process pool or a Dask cluster),
a bounded window at a time; each worker runs
:func:`~pursuit_ocp.sweeps.worker.run_point` (plain data in, plain data out)
and the parent records every result as it arrives, one commit each. A worker
that dies loses its points, which are run once more; Ctrl-C stops the run
cleanly, and re-running on the same store resumes.
"""

from __future__ import annotations

import collections
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional, Union

from .backends import Backend, DaskCluster, LocalPool, result_of
from .spec import Sweep, SweepPoint
from .store import ResultStore
from .worker import solver_spec, worker_name

__all__ = ["run_sweep", "SweepRun", "SweepProgress"]

PathLike = Union[str, Path]


@dataclass(frozen=True)
class SweepProgress:
    """Where a run stands, passed to the ``progress`` callback of :func:`run_sweep`.

    Attributes
    ----------
    total : int
        Points of the sweep.
    finished : int
        Points done or failed, including those finished before this run.
    failed : int
        Points failed (of ``finished``).
    initial : int
        ``finished`` when this run started.
    last : dict or None
        The result just recorded (None for the first call), with its ``key``.
    """

    total: int
    finished: int
    failed: int
    initial: int
    last: Optional[dict[str, Any]] = None


@dataclass(frozen=True)
class SweepRun:
    """What a run of :func:`run_sweep` did.

    Attributes
    ----------
    store : Path
    total, done, failed, pending : int
        Points of the sweep by status at the end (``pending`` > 0 after an interrupt).
    ran : int
        Points run (and recorded) by this run.
    skipped : int
        Points already finished when the run started.
    redone : int
        Points a dead run left ``running`` that were run again.
    given_up : int
        Points marked failed because they had been interrupted too often.
    workers : str
        ``'local:N'`` or the scheduler address.
    wall_time_s : float
    interrupted : bool
        True when stopped by Ctrl-C.
    """

    store: Path
    total: int
    done: int
    failed: int
    pending: int
    ran: int
    skipped: int
    redone: int
    given_up: int
    workers: str
    wall_time_s: float
    interrupted: bool = False


def run_sweep(
    sweep: Sweep,
    store: PathLike,
    *,
    workers: Optional[int] = None,
    scheduler: Optional[str] = None,
    retry_failed: bool = False,
    timeout: Optional[float] = None,
    progress: Optional[Callable[[SweepProgress], None]] = None,
) -> SweepRun:
    """Run every unfinished point of a sweep, recording each in the store as it finishes.

    Parameters
    ----------
    sweep : Sweep
    store : str or Path
        SQLite file, created when missing; re-running on it resumes.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``); not with ``scheduler``.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler to run the points on instead.
    retry_failed : bool
        Run points that failed before once more.
    timeout : float, optional
        Seconds after which a point is given up (``failed``); local pool only.
    progress : callable, optional
        Called with a :class:`SweepProgress` at the start and after every point.

    Returns
    -------
    SweepRun

    Raises
    ------
    ValueError
        Both ``workers`` and ``scheduler``, or ``workers`` < 1.
    StoreError
        The store is unusable or in use by another run.
    ClusterError
        Dask is missing or the scheduler cannot be reached.
    KeyboardInterrupt
        Never: Ctrl-C stops the run cleanly (``interrupted`` is True).
    """
    workers = _worker_count(workers, scheduler)
    wall = time.perf_counter()
    keys = [p.key for p in sweep.points]
    with ResultStore(store) as db:
        run = _Run(sweep, db, keys, retry_failed, progress)
        run.report()
        backend, interrupted = _drive(run, sweep, scheduler, workers, timeout)
        status = db.statuses(keys)
    return _summary(run, store, keys, status, backend, wall, interrupted)


def _worker_count(workers: Optional[int], scheduler: Optional[str]) -> int:
    """The local worker count (default ``os.cpu_count()``), checked against ``scheduler``."""
    if scheduler is not None and workers is not None:
        raise ValueError("give workers or scheduler, not both")
    workers = max(1, os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    return workers


def _drive(
    run: _Run,
    sweep: Sweep,
    scheduler: Optional[str],
    workers: int,
    timeout: Optional[float],
) -> tuple[Optional[Backend], bool]:
    """Run the pending points to the end (or Ctrl-C); the back end used (closed by now,
    None if nothing was pending) and whether the run was interrupted."""
    db = run.db
    interrupted = False
    backend: Optional[Backend] = None
    try:
        if run.todo:
            backend = _start_backend(sweep, scheduler, workers, len(run.todo))
        while run.todo or run.in_flight:
            assert backend is not None  # started: there are points to run
            try:
                run.hand_out(backend, timeout)
                run.collect(backend)
            except LocalPool.broken:  # a pool worker died: its points are redone (once)
                run.requeue_lost()
                assert isinstance(backend, LocalPool)  # Dask reruns lost tasks itself
                backend.restart()
    except KeyboardInterrupt:
        interrupted = True
        db.unmark(run.unfinished_keys())
    finally:
        if backend is not None:
            backend.close(now=interrupted)
    return backend, interrupted


def _summary(
    run: _Run,
    store: PathLike,
    keys: list[str],
    status: dict[str, str],
    backend: Optional[Backend],
    wall: float,
    interrupted: bool,
) -> SweepRun:
    """The :class:`SweepRun` of a finished run (``wall``: its start, perf_counter s)."""
    counts = collections.Counter(status.values())
    return SweepRun(
        store=Path(store),
        total=len(keys),
        done=counts["done"],
        failed=counts["failed"],
        pending=counts["pending"] + counts["running"],
        ran=run.ran,
        skipped=run.initial,
        redone=run.redone,
        given_up=run.given_up,
        workers=backend.name if backend is not None else "none",
        wall_time_s=time.perf_counter() - wall,
        interrupted=interrupted,
    )


def _start_backend(sweep: Sweep, scheduler: Optional[str], workers: int, pending: int) -> Backend:
    """The Dask cluster at ``scheduler``, or a local pool of at most ``pending`` workers."""
    spec = solver_spec(sweep)
    return DaskCluster(scheduler, spec) if scheduler else LocalPool(min(workers, pending), spec)


class _Run:
    """The parent's side of one run over an open store: what is pending, in flight, done.

    Made with the store open: adds the sweep's points, recovers what a dead run
    left ``running``, and counts what is finished already.
    """

    def __init__(
        self,
        sweep: Sweep,
        db: ResultStore,
        keys: list[str],
        retry_failed: bool,
        progress: Optional[Callable[[SweepProgress], None]],
    ):
        self.sweep, self.db, self.progress, self.total = sweep, db, progress, len(keys)
        db.add(sweep)
        self.redone, self.given_up = db.recover(retry_failed=retry_failed)
        status = db.statuses(keys)
        self.todo = collections.deque(p for p in sweep.points if status[p.key] == "pending")
        self.failed = sum(s == "failed" for s in status.values())
        self.initial = self.finished = len(keys) - len(self.todo)
        self.ran, self.run_id = 0, worker_name()
        self.in_flight: dict[Any, SweepPoint] = {}  # future (local or Dask) -> point
        self.handing: Optional[SweepPoint] = None  # the point being submitted

    def report(self, last: Optional[dict[str, Any]] = None) -> None:
        """Tell the ``progress`` callback (if any) where the run stands."""
        if self.progress is not None:
            self.progress(SweepProgress(self.total, self.finished, self.failed, self.initial, last))

    def hand_out(self, backend: Backend, timeout: Optional[float]) -> None:
        """Submit pending points until the back end's window is full."""
        while self.todo and len(self.in_flight) < backend.window:
            self.handing = self.todo.popleft()
            self.db.mark_running(self.handing.key, self.run_id)
            data = self.sweep.scenario_data(self.handing)
            self.in_flight[backend.submit(self.handing.key, data, timeout)] = self.handing
            self.handing = None

    def collect(self, backend: Backend) -> None:
        """Wait for finished points and record each (a broken pool raises here)."""
        for future in backend.wait(self.in_flight):
            result = result_of(future)
            point = self.in_flight.pop(future)
            self.db.record(point.key, result)
            self.ran, self.finished = self.ran + 1, self.finished + 1
            self.failed += result["status"] == "failed"
            self.report(dict(result, key=point.key))

    def requeue_lost(self) -> None:
        """After a worker died: its points go back to pending once, then count as failed."""
        points = list(self.in_flight.values()) + ([self.handing] if self.handing else [])
        again = set(
            self.db.release([p.key for p in points], "a worker process died while running it")
        )
        self.todo.extendleft(reversed([p for p in points if p.key in again]))
        self.finished += len(points) - len(again)
        self.failed += len(points) - len(again)
        self.in_flight.clear()
        self.handing = None

    def unfinished_keys(self) -> list[str]:
        """Keys of the points in flight or being submitted (to unmark on Ctrl-C)."""
        return [p.key for p in self.in_flight.values()] + (
            [self.handing.key] if self.handing else []
        )
