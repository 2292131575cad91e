"""Where a sweep's points run: a local process pool, or a Dask cluster.

Both back ends take points with ``submit`` (a future each), report finished
ones with ``wait``, hand out ``window`` points at a time and ``close``. Only the
local pool can break (``LocalPool.broken``: a worker died), and only it has a
``restart``; Dask reschedules a lost worker's tasks by itself.

Local pool: ``concurrent.futures.ProcessPoolExecutor`` with spawned workers
whose solver chatter (stdout/stderr) is discarded, that ignore Ctrl-C (the
parent stops them) and exit when the parent dies. Dask: ``scheduler=
'tcp://HOST:PORT'`` connects a ``dask.distributed.Client`` (the optional
``distributed`` extra); start workers with ``--nthreads 1`` and as many
``--nworkers`` as cores, since one worker process runs one point at a time.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from concurrent.futures.process import BrokenProcessPool
from collections.abc import Iterable
from typing import Any, Optional, Union

from ..errors import ClusterError
from .worker import SolverSpec, init_pool_worker, run_point, warm_solvers

__all__ = ["LocalPool", "DaskCluster", "result_of", "WINDOW_PER_WORKER"]

#: A point's future in the local pool (Dask's futures, untyped, have the same ``result()``).
PointFuture = cf.Future[dict[str, Any]]

#: Points handed out per worker slot at a time (the rest wait in the parent, 'pending').
WINDOW_PER_WORKER = 2


class LocalPool:
    """``workers`` spawned processes (see the module docstring).

    Parameters
    ----------
    workers : int
        Worker processes.
    spec : tuple
        What each worker builds first (:func:`~pursuit_ocp.sweeps.worker.warm_solvers`).
    """

    #: A worker died: the pool is unusable until :meth:`restart`.
    broken = BrokenProcessPool

    def __init__(self, workers: int, spec: SolverSpec):
        self.workers, self.spec = workers, spec
        self.window = WINDOW_PER_WORKER * workers
        self.name = f"local:{workers}"
        self._start()

    def _start(self) -> None:
        self.pool = cf.ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=init_pool_worker,
            initargs=(self.spec, os.getpid()),
        )

    def submit(self, key: str, data: dict[str, Any], timeout: Optional[float]) -> PointFuture:
        """Run :func:`~pursuit_ocp.sweeps.worker.run_point` on ``data``; a future."""
        return self.pool.submit(run_point, data, timeout)

    def wait(self, futures: Iterable[PointFuture]) -> set[PointFuture]:
        """Block until one of ``futures`` is done; those done."""
        return cf.wait(list(futures), return_when=cf.FIRST_COMPLETED).done

    def restart(self) -> None:
        """A fresh pool after a worker died (the running points are lost)."""
        self.close(now=True)
        self._start()

    def close(self, now: bool = False) -> None:
        """Shut down; ``now``: terminate running points instead of waiting for them."""
        if now:  # do not wait for running points
            for proc in list(getattr(self.pool, "_processes", {}).values()):
                proc.terminate()
        self.pool.shutdown(wait=True, cancel_futures=True)


class DaskCluster:
    """A ``dask.distributed.Client`` on a running scheduler.

    Dask reschedules the tasks of a worker that dies by itself, so a cluster
    never breaks and has nothing to restart.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` of the scheduler.
    spec : tuple
        What each worker builds first (:func:`~pursuit_ocp.sweeps.worker.warm_solvers`).

    Raises
    ------
    ClusterError
        Dask is missing or the scheduler cannot be reached.
    """

    def __init__(self, address: str, spec: SolverSpec):
        try:
            import distributed
        except ImportError:
            raise ClusterError(
                "--scheduler needs Dask: pip install 'pursuit-ocp[distributed]' "
                "(or: pip install '.[distributed]')"
            ) from None
        try:
            self.client = distributed.Client(address, timeout=20, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(
                f"cannot connect to the Dask scheduler at {address}: "
                f"{' '.join(str(exc).split()) or type(exc).__name__}"
            ) from None
        self._done = distributed.as_completed(loop=self.client.loop, raise_errors=False)
        threads = sum(self.client.nthreads().values())
        self.window = max(2, WINDOW_PER_WORKER * threads)
        self.name = address
        try:
            self.client.run(warm_solvers, spec)  # once per worker process, now
        except Exception:  # pragma: no cover - workers build on first use then
            pass

    def submit(self, key: str, data: dict[str, Any], timeout: Optional[float]) -> Any:
        """Run :func:`~pursuit_ocp.sweeps.worker.run_point` on ``data`` as task
        ``pursuit-point-<key>``; a future."""
        future = self.client.submit(
            run_point, data, timeout, key=f"pursuit-point-{key}", pure=False
        )
        self._done.add(future)
        return future

    def wait(self, futures: Iterable[Any]) -> set[Any]:
        """Block until some submitted tasks are done; those done."""
        return set(self._done.next_batch(block=True))

    def close(self, now: bool = False) -> None:
        """Disconnect (the cluster's workers stay up)."""
        self.client.close()


#: Where a run's points go (both have the same interface).
Backend = Union[LocalPool, DaskCluster]


def result_of(future: PointFuture) -> dict[str, Any]:
    """The worker's result, or a failure record when the task itself raised."""
    try:
        return future.result()
    except BrokenProcessPool:
        raise
    except Exception as exc:  # e.g. Dask's KilledWorker
        return {
            "status": "failed",
            "error": " ".join(f"{type(exc).__name__}: {exc}".split())[:500],
            "worker": None,
        }
