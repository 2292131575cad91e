"""What a sweep's worker process runs: one point at a time, with its solvers built once.

:func:`run_point` takes a point's scenario as plain data and returns its
result as plain data (never raising), so it runs the same in a local process
pool or on a Dask worker. Workers build their solvers once
(:func:`warm_solvers`, in the pool's initializer :func:`init_pool_worker`;
the transcriptions are cached per process by
:func:`~pursuit_ocp.solvers.backends.get_transcription`) and every later
point reuses them. A point's ``timeout`` is enforced by an interval timer in
the process's main thread (see :func:`run_point`).
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from types import FrameType
from typing import Any, Optional

from ..app import run_scenario
from ..scenario.loader import scenario_from_dict
from ..solvers.backends import AUTO_BACKEND, get_transcription
from .spec import Sweep

__all__ = ["run_point", "warm_solvers", "init_pool_worker", "solver_spec", "worker_name"]

#: ``(n_obstacles, nodes, safety_epsilon, tolerance, backend)``: what a worker builds.
SolverSpec = tuple[int, int, float, float, str]

_RUN_LOCK = threading.Lock()  # one point at a time per process (Dask threads)


def worker_name() -> str:
    """``'host:pid'`` of this process (recorded with every result, and as the run's id)."""
    return f"{socket.gethostname()}:{os.getpid()}"


def solver_spec(sweep: Sweep) -> SolverSpec:
    """What :func:`warm_solvers` builds for ``sweep``: ``(n_obstacles, nodes,
    safety_epsilon, tolerance, backend)`` of its base (shared by every point)."""
    cfg = sweep.base.solver
    return (len(sweep.base.obstacles), cfg.nodes, cfg.safety_epsilon, cfg.tolerance, cfg.backend)


def warm_solvers(spec: SolverSpec) -> float:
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
    m, nodes, eps, tol, backend = spec
    primary = AUTO_BACKEND if backend == "auto" else backend
    with _RUN_LOCK:
        return sum(
            get_transcription(m, nodes, safety_epsilon=eps, tolerance=tol, solver=s)[1]
            for s in dict.fromkeys((primary, "ipopt"))
        )


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:  # the parent died (even by kill -9): stop at once
            os._exit(1)


def init_pool_worker(spec: SolverSpec, parent: int) -> None:
    """Process-pool initializer: quiet, parent-bound, solvers built.

    Parameters
    ----------
    spec : tuple
        As for :func:`warm_solvers`.
    parent : int
        The parent's pid: the worker exits as soon as its parent is gone.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    devnull = os.open(os.devnull, os.O_WRONLY)
    for fd in (1, 2):  # CasADi/IPOPT warnings would garble the progress bar
        os.dup2(devnull, fd)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    warm_solvers(spec)


class _PointTimeout(BaseException):
    """Raised by the alarm; a BaseException, so that no ``except Exception`` keeps it."""


_ARMED = False


def _expired(frame: FrameType, event: str, arg: Any) -> None:
    """Trace function set once the time is up: raises at the next line of Python code."""
    if _ARMED:
        raise _PointTimeout()


def _alarm(signum: int, frame: Optional[FrameType]) -> None:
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
        except _PointTimeout:  # fired before the flag was down: try again
            continue


def run_point(data: dict[str, Any], timeout: Optional[float] = None) -> dict[str, Any]:
    """Run one point: validate its scenario, plan it (open loop) or fly it (closed loop).

    Parameters
    ----------
    data : dict
        The point's scenario as plain data (:meth:`~pursuit_ocp.sweeps.spec.Sweep.scenario_data`).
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
        out: dict[str, Any] = {
            "status": "failed",
            "outcome": None,
            "metrics": None,
            "solve_time_s": None,
            "build_time_s": None,
            "worker": worker_name(),
            "error": None,
        }
        try:
            try:
                if alarm:
                    assert timeout is not None  # alarm needs a timeout
                    _arm(float(timeout))
                out.update(_run(data), status="done")
            finally:
                if alarm:
                    _disarm()
        except _PointTimeout:
            out.update(status="failed", error=f"timeout: not finished after {timeout:g} s")
        except Exception as exc:  # one bad point must not end the sweep
            text = " ".join(f"{type(exc).__name__}: {exc}".split())
            out["error"] = text[:500]
        out["wall_time_s"] = time.perf_counter() - start
        return out


def _run(data: dict[str, Any]) -> dict[str, Any]:
    """The point's scenario run (:func:`~pursuit_ocp.app.run_scenario`, not certified) as
    the result fields of :func:`run_point`."""
    run = run_scenario(scenario_from_dict(data), certify=False)
    metrics = run.metrics.to_dict() if run.metrics is not None else None
    if run.mission is not None:
        replans = run.mission.replans
        assert metrics is not None  # a mission always has its metrics
        metrics = dict(
            metrics, replans=len(replans), fallbacks=sum(bool(r["fallback"]) for r in replans)
        )
    return {
        "outcome": run.outcome,
        "metrics": metrics,
        "solve_time_s": run.solve_time_s,
        "build_time_s": run.build_time_s,
    }
