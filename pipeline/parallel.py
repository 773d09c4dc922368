"""Where a stage's independent tasks run: in this process, a local process pool, or a Dask cluster.

Every parallel stage (retarget's takes, sample's chunks of demos, learn's models, starts and plans, evaluate's
and predict's reaches) maps one function over its tasks through :func:`parallel_map`, which yields the results in task order
whatever finishes first, so a table does not depend on where its tasks ran. :class:`Executor` says where:

* ``executor: local`` (the default): ``workers`` processes of a ``ProcessPoolExecutor`` (one task or one
  worker: in this process);
* ``executor: dask``: the ``dask.distributed`` cluster whose scheduler is at ``scheduler``, or, with an empty
  ``scheduler``, a ``LocalCluster`` of ``workers`` single-threaded processes started on first use and kept for
  the rest of the run (one per process, closed at exit). Tasks go into the scheduler's graph, not scattered
  to a worker, so when a worker dies mid-task the scheduler reruns its tasks on another one (up to
  ``distributed.scheduler.allowed-failures`` times); past that the stage fails, and publishes nothing.

``shared`` is data every task needs (learn's quadratic models): it is sent once per worker process (the pool's
initializer; Dask: scattered to every worker, so a dead worker's replacement copies it from another), not
once per task. Dask is imported only when ``executor: dask`` is used.
"""

from __future__ import annotations

import atexit
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from pipeline.errors import InputError

__all__ = ["EXECUTORS", "RUN_KEYS", "Executor", "close_clusters", "exit_with_parent", "parallel_map"]

EXECUTORS = ("local", "dask")
#: the parameters that say where a stage ran, not what it computed (kept out of the tables' provenance)
RUN_KEYS = ("executor", "scheduler", "workers")
#: seconds to wait for a scheduler at an address before calling it unreachable
CONNECT_TIMEOUT_S = 20


@dataclass(frozen=True)
class Executor:
    """``executor`` (local | dask), the Dask ``scheduler`` address ("" = a LocalCluster for the run) and
    ``workers`` (the local pool's processes, or the LocalCluster's)."""

    executor: str = "local"
    scheduler: str = ""
    workers: int = 1

    def __post_init__(self) -> None:
        if self.executor not in EXECUTORS:
            raise InputError(f"executor: expected one of {', '.join(EXECUTORS)}, got {self.executor!r}")
        if int(self.workers) < 1:
            raise InputError(f"workers: expected a whole number >= 1, got {self.workers!r}")

    @classmethod
    def from_params(cls, params: dict) -> Executor:
        """The executor of a stage's parameter section (keys ``executor``, ``scheduler``, ``workers``)."""
        return cls(
            str(params.get("executor", "local")), str(params.get("scheduler") or ""), int(params.get("workers", 1))
        )


def parallel_map(
    fn: Callable,
    tasks: Iterable[Sequence],
    executor: Executor | None = None,
    *,
    shared: tuple = (),
    single_threaded: bool = False,
) -> Iterator[Any]:
    """``fn(*shared, *task)`` for each task, yielded in task order. ``fn`` must be a module-level function
    (it is pickled by name); ``single_threaded`` runs each task under one BLAS thread (many small solves run
    slower with a threaded BLAS on a loaded machine). A task's exception is raised here, and the tasks not yet
    run are cancelled."""
    executor = executor or Executor()
    tasks = [tuple(t) for t in tasks]
    if executor.executor == "dask":
        yield from _dask_map(fn, tasks, executor, shared, single_threaded)
    elif executor.workers > 1 and len(tasks) > 1:
        yield from _pool_map(fn, tasks, min(executor.workers, len(tasks)), shared, single_threaded)
    else:
        for task in tasks:
            yield _call(fn, shared, task, single_threaded)


def _call(fn: Callable, shared: tuple, task: tuple, single_threaded: bool) -> Any:
    if not single_threaded:
        return fn(*shared, *task)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return fn(*shared, *task)


# -- local: a process pool ------------------------------------------------------------------------------------

_WORKER: dict = {}
#: seconds between a worker's checks that the process that started it is alive
PARENT_POLL_S = 0.5


def exit_with_parent() -> None:
    """In a pool worker: end this process when its parent is gone. A parent killed by SIGKILL runs no clean-up,
    and its workers, blocked on a queue their siblings still hold open, would otherwise run on as orphans.

    Ctrl-C (SIGINT, sent to the whole process group) ends the worker at once and quietly: the parent reports
    the interrupt and publishes nothing, where each worker would otherwise print its own traceback."""
    import os
    import signal
    import time

    signal.signal(signal.SIGINT, lambda *_: os._exit(130))
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _init_worker(shared: tuple, single_threaded: bool) -> None:
    exit_with_parent()
    if single_threaded:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    _WORKER["shared"] = shared


def _call_in_worker(fn: Callable, task: tuple) -> Any:
    return fn(*_WORKER["shared"], *task)


def _pool_map(fn, tasks, workers: int, shared: tuple, single_threaded: bool) -> Iterator[Any]:
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(shared, single_threaded))
    try:
        futures: list = [pool.submit(_call_in_worker, fn, task) for task in tasks]
        for i, future in enumerate(futures):
            yield future.result()
            futures[i] = None  # the result is the consumer's now: a stage that publishes as results come holds one
    finally:  # a failed or abandoned map stops its workers instead of leaving them to finish the queue
        pool.shutdown(cancel_futures=True)


# -- dask ------------------------------------------------------------------------------------------------------

_CLIENTS: dict[tuple[str, int], Any] = {}
_LOCK = threading.Lock()


def _client(executor: Executor):
    """The Dask client of ``executor``: connected to its scheduler, or to a LocalCluster started for the run."""
    key = (executor.scheduler, executor.workers if not executor.scheduler else 0)
    with _LOCK:
        client = _CLIENTS.get(key)
        if client is not None and client.status == "running":
            return client
        from distributed import Client, LocalCluster

        if executor.scheduler:
            try:
                client = Client(executor.scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(
                    f"scheduler: cannot reach a Dask scheduler at {executor.scheduler!r} "
                    f"within {CONNECT_TIMEOUT_S} s ({type(exc).__name__}: {exc})"
                ) from None
        else:
            cluster = LocalCluster(
                n_workers=executor.workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster, set_as_default=False)
        _CLIENTS[key] = client
        return client


def close_clusters() -> None:
    """Close every client this process opened, and the LocalClusters it started."""
    with _LOCK:
        clients = list(_CLIENTS.values())
        _CLIENTS.clear()
    for client in clients:
        cluster = client.cluster
        client.close()
        if cluster is not None:
            cluster.close()


atexit.register(close_clusters)


def _dask_map(fn, tasks, executor: Executor, shared: tuple, single_threaded: bool) -> Iterator[Any]:
    if not tasks:
        return
    client = _client(executor)
    with warnings.catch_warnings():
        # the tasks' data goes into the graph on purpose: the scheduler can rerun a dead worker's tasks
        warnings.filterwarnings("ignore", message=".*[Ll]arge graph.*")
        # the shared data straight to every worker (not through the scheduler: it may be gigabytes), so that a
        # worker that dies leaves copies on the others
        held = client.scatter([shared], broadcast=True, hash=False)[0] if shared else ()
        futures = client.map(
            _call,
            [fn] * len(tasks),
            [held] * len(tasks),
            tasks,
            [single_threaded] * len(tasks),
            pure=False,
        )
    try:
        for i, future in enumerate(futures):
            yield future.result()
            futures[i] = None  # the result leaves the cluster's memory once it is here
    finally:
        client.cancel([f for f in futures if f is not None] + ([held] if shared else []))
