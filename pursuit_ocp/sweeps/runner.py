"""Running a sweep: a local process pool, or a Dask cluster; the parent writes the store.

:func:`run_sweep` puts the sweep's points in the store, redoes what a dead run
left unfinished, and hands the pending points to workers, a bounded window at
a time; each worker runs :func:`run_point` (plain data in, plain data out) and
the parent records every result as it arrives, one commit each. Workers build
their solvers once (:func:`warm_solvers` in the pool's initializer; the
transcriptions are cached per process by
:func:`~pursuit_ocp.direct.get_transcription`), and every later point reuses them.

Local pool: ``concurrent.futures.ProcessPoolExecutor`` with spawned workers
whose solver chatter (stdout/stderr) is discarded, that ignore Ctrl-C (the
parent stops them) and exit when the parent dies. Dask: ``scheduler=
'tcp://HOST:PORT'`` connects a ``dask.distributed.Client`` (the optional
``distributed`` extra); start workers with ``--nthreads 1`` and as many
``--nworkers`` as cores, since one worker process runs one point at a time.
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Union

from ..errors import ClusterError
from .spec import Sweep
from .store import ResultStore

__all__ = ["run_sweep", "run_point", "warm_solvers", "SweepRun", "SweepProgress"]

PathLike = Union[str, Path]
#: Points handed out per worker slot at a time (the rest wait in the parent, 'pending').
WINDOW_PER_WORKER = 2
_RUN_LOCK = threading.Lock()            # one point at a time per process (Dask threads)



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
    last: Optional[dict] = None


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


# ------------------------------------------------------------------- workers

def _whoami() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _solver_spec(sweep: Sweep) -> tuple:
    cfg = sweep.base.solver
    return (len(sweep.base.obstacles), cfg.nodes, cfg.safety_epsilon, cfg.tolerance, cfg.backend)


def warm_solvers(spec: tuple) -> float:
    """Build (once per process) the transcriptions a sweep's points use.

    Parameters
    ----------
    spec : tuple
        ``(n_obstacles, nodes, safety_epsilon, tolerance, backend)``.

    Returns
    -------
    float
        Seconds spent building (0 when they were built already).
    """
    from ..solvers.transcription import get_transcription
    from ..planning.multistart import AUTO_BACKEND

    m, nodes, eps, tol, backend = spec
    primary = AUTO_BACKEND if backend == "auto" else backend
    with _RUN_LOCK:
        return sum(get_transcription(m, nodes, safety_epsilon=eps, tolerance=tol, solver=s)[1]
                   for s in dict.fromkeys((primary, "ipopt")))


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:      # the parent died (even by kill -9): stop at once
            os._exit(1)


def _init_worker(spec: tuple, parent: int) -> None:
    """Process-pool initializer: quiet, parent-bound, solvers built."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    devnull = os.open(os.devnull, os.O_WRONLY)
    for fd in (1, 2):                   # CasADi/IPOPT warnings would garble the progress bar
        os.dup2(devnull, fd)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    warm_solvers(spec)


class _PointTimeout(BaseException):
    """Raised by the alarm; a BaseException, so that no ``except Exception`` keeps it."""


_ARMED = False


def _expired(frame, event, arg):
    """Trace function set once the time is up: raises at the next line of Python code."""
    if _ARMED:
        raise _PointTimeout()


def _alarm(signum, frame):
    """The time is up. A raise that lands inside a solver call becomes a failed solve
    (CasADi checks signals), so the next line of Python code raises too (tracing)."""
    if not _ARMED:
        return
    sys.settrace(_expired)
    while frame is not None:
        frame.f_trace = _expired
        frame = frame.f_back
    raise _PointTimeout()


def _arm(seconds: float) -> None:
    """Raise _PointTimeout after ``seconds`` (and every 50 ms after, until disarmed)."""
    global _ARMED
    signal.signal(signal.SIGALRM, _alarm)
    _ARMED = True
    signal.setitimer(signal.ITIMER_REAL, seconds, 0.05)


def _disarm() -> None:
    global _ARMED
    while True:
        try:
            _ARMED = False
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            sys.settrace(None)
            return
        except _PointTimeout:           # fired before the flag was down: try again
            continue


def run_point(data: dict, timeout: Optional[float] = None) -> dict:
    """Run one point: validate its scenario, plan it (open loop) or fly it (closed loop).

    Parameters
    ----------
    data : dict
        The point's scenario as plain data (:meth:`~pursuit_ocp.sweep.Sweep.scenario_data`).
    timeout : float, optional
        Give up after this many seconds (checked between solver calls; only in a
        process's main thread, i.e. in the local pool).

    Returns
    -------
    dict
        ``status`` ('done' or 'failed'), ``outcome``, ``metrics`` (the contract's
        metrics object, plus ``replans`` and ``fallbacks`` in closed loop),
        ``solve_time_s`` (all solves), ``build_time_s`` (solver construction in
        this point: 0 once the worker's solvers exist), ``wall_time_s``,
        ``worker`` (host:pid) and ``error`` (one line, or None). Never raises.
    """
    alarm = bool(timeout) and threading.current_thread() is threading.main_thread()
    with _RUN_LOCK:
        start = time.perf_counter()
        out = {"status": "failed", "outcome": None, "metrics": None, "solve_time_s": None,
               "build_time_s": None, "worker": _whoami(), "error": None}
        try:
            try:
                if alarm:
                    _arm(float(timeout))
                out.update(_run(data), status="done")
            finally:
                if alarm:
                    _disarm()
        except _PointTimeout:
            out.update(status="failed", error=f"timeout: not finished after {timeout:g} s")
        except Exception as exc:        # one bad point must not end the sweep
            text = " ".join(f"{type(exc).__name__}: {exc}".split())
            out["error"] = text[:500]
        out["wall_time_s"] = time.perf_counter() - start
        return out


def _run(data: dict) -> dict:
    from ..scenario.loader import scenario_from_dict
    from ..evaluation.metrics import compute_metrics
    from ..evaluation.results import outcome_of

    scenario = scenario_from_dict(data)
    if scenario.closed_loop:
        from ..mission.loop import run_mission

        mission = run_mission(scenario)
        metrics = dict(mission.metrics.to_dict(), replans=len(mission.replans),
                       fallbacks=sum(bool(r["fallback"]) for r in mission.replans))
        return {"outcome": mission.outcome, "metrics": metrics,
                "solve_time_s": sum(r["solve_time_s"] for r in mission.replans),
                "build_time_s": sum(p.stats.build_time_s for p in mission.plans)}
    from ..planning.multistart import plan

    result = plan(scenario, method="indirect" if scenario.solver.method == "indirect"
                  else "direct")
    metrics = compute_metrics(result.trajectory, scenario) \
        if result.trajectory is not None else None
    return {"outcome": outcome_of(result, metrics),
            "metrics": metrics.to_dict() if metrics is not None else None,
            "solve_time_s": result.stats.solve_time_s, "build_time_s": result.stats.build_time_s}


# ------------------------------------------------------------------ back ends

class _LocalPool:
    """``workers`` spawned processes."""

    broken = BrokenProcessPool

    def __init__(self, workers: int, spec: tuple):
        self.workers, self.spec = workers, spec
        self.window = WINDOW_PER_WORKER * workers
        self.name = f"local:{workers}"
        self._start()

    def _start(self) -> None:
        self.pool = cf.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker, initargs=(self.spec, os.getpid()))

    def submit(self, key: str, data: dict, timeout: Optional[float]):
        return self.pool.submit(run_point, data, timeout)

    def wait(self, futures):
        return cf.wait(list(futures), return_when=cf.FIRST_COMPLETED).done

    def restart(self) -> None:
        self.close(now=True)
        self._start()

    def close(self, now: bool = False) -> None:
        if now:                         # do not wait for running points
            for proc in list(getattr(self.pool, "_processes", {}).values()):
                proc.terminate()
        self.pool.shutdown(wait=True, cancel_futures=True)


class _DaskCluster:
    """A ``dask.distributed.Client`` on a running scheduler."""

    broken = ()

    def __init__(self, address: str, spec: tuple):
        try:
            import distributed
        except ImportError:
            raise ClusterError("--scheduler needs Dask: pip install 'pursuit-ocp[distributed]' "
                               "(or: pip install '.[distributed]')") from None
        try:
            self.client = distributed.Client(address, timeout=20, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(f"cannot connect to the Dask scheduler at {address}: "
                               f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        self._done = distributed.as_completed(loop=self.client.loop, raise_errors=False)
        threads = sum(self.client.nthreads().values())
        self.window = max(2, WINDOW_PER_WORKER * threads)
        self.name = address
        try:
            self.client.run(warm_solvers, spec)    # once per worker process, now
        except Exception:               # pragma: no cover - workers build on first use then
            pass

    def submit(self, key: str, data: dict, timeout: Optional[float]):
        future = self.client.submit(run_point, data, timeout, key=f"pursuit-point-{key}",
                                    pure=False)
        self._done.add(future)
        return future

    def wait(self, futures):
        return set(self._done.next_batch(block=True))

    def restart(self) -> None:          # pragma: no cover - never broken
        pass

    def close(self, now: bool = False) -> None:
        self.client.close()


# ------------------------------------------------------------------ the run

def run_sweep(sweep: Sweep, store: PathLike, *, workers: Optional[int] = None,
              scheduler: Optional[str] = None, retry_failed: bool = False,
              timeout: Optional[float] = None,
              progress: Optional[Callable[[SweepProgress], None]] = None) -> SweepRun:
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
    StoreError
        The store is unusable or in use by another run.
    ClusterError
        Dask is missing or the scheduler cannot be reached.
    KeyboardInterrupt
        Never: Ctrl-C stops the run cleanly (``interrupted`` is True).
    """
    if scheduler is not None and workers is not None:
        raise ValueError("give workers or scheduler, not both")
    workers = max(1, os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    wall = time.perf_counter()
    keys = [p.key for p in sweep.points]
    with ResultStore(store) as db:
        db.add(sweep)
        redone, given_up = db.recover(retry_failed=retry_failed)
        status = db.statuses(keys)
        todo = collections.deque(p for p in sweep.points if status[p.key] == "pending")
        failed = sum(s == "failed" for s in status.values())
        initial = finished = len(keys) - len(todo)
        report = (lambda last=None: progress(SweepProgress(len(keys), finished, failed,
                                                           initial, last))) \
            if progress is not None else (lambda last=None: None)
        report()
        ran, interrupted, backend, run_id = 0, False, None, _whoami()
        in_flight: dict = {}                # future -> point
        handing = None                      # the point being submitted
        try:
            if todo:
                backend = _DaskCluster(scheduler, _solver_spec(sweep)) if scheduler else \
                    _LocalPool(min(workers, len(todo)), _solver_spec(sweep))
            while todo or in_flight:
                try:
                    while todo and len(in_flight) < backend.window:
                        handing = todo.popleft()
                        db.mark_running(handing.key, run_id)
                        data = sweep.scenario_data(handing)
                        in_flight[backend.submit(handing.key, data, timeout)] = handing
                        handing = None
                    for future in backend.wait(in_flight):
                        result = _result_of(future)     # (a broken pool raises here)
                        point = in_flight.pop(future)
                        db.record(point.key, result)
                        ran, finished = ran + 1, finished + 1
                        failed += result["status"] == "failed"
                        report(dict(result, key=point.key))
                except backend.broken:  # a worker died: its points are redone (once)
                    points = list(in_flight.values()) + ([handing] if handing else [])
                    again = set(db.release([p.key for p in points],
                                           "a worker process died while running it"))
                    todo.extendleft(reversed([p for p in points if p.key in again]))
                    finished += len(points) - len(again)
                    failed += len(points) - len(again)
                    in_flight.clear()
                    handing = None
                    backend.restart()
        except KeyboardInterrupt:
            interrupted = True
            db.unmark([p.key for p in in_flight.values()] + ([handing.key] if handing else []))
        finally:
            if backend is not None:
                backend.close(now=interrupted)
        status = db.statuses(keys)
    counts = collections.Counter(status.values())
    return SweepRun(store=Path(store), total=len(keys), done=counts["done"],
                    failed=counts["failed"], pending=counts["pending"] + counts["running"],
                    ran=ran, skipped=initial, redone=redone, given_up=given_up,
                    workers=backend.name if backend is not None else "none",
                    wall_time_s=time.perf_counter() - wall, interrupted=interrupted)


def _result_of(future) -> dict:
    """The worker's result, or a failure record when the task itself raised."""
    try:
        return future.result()
    except BrokenProcessPool:
        raise
    except Exception as exc:            # e.g. Dask's KilledWorker
        return {"status": "failed", "error": " ".join(f"{type(exc).__name__}: {exc}".split())
                [:500], "worker": None}
