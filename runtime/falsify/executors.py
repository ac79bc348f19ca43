"""Where episodes run: one seam, concurrent.futures.Executor, with two engines behind it.

- local: a process pool (spawn context: each worker starts clean and owns one simulator client),
  one worker per core by default;
- dask: a Dask distributed cluster via `Client(address).get_executor()`; without an address a
  LocalCluster is started on 127.0.0.1 only (no dashboard), so nothing listens elsewhere;
- inline: this process, one task at a time, run when it is submitted (a Python objective that
  returns in microseconds, where a pool's start-up and hand-offs would dominate).

`Engine.recover()` replaces a local pool whose worker died or hung (a process pool cannot cancel a
running task); on Dask the cluster itself restarts dead workers, and a hung task is abandoned.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from cegis.diagnostics import CegisError


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


# One thread per numeric library in a worker, as Dask's nanny sets for its workers too: the pool
# already runs one episode per core, so more threads would only contend for the same cores.
_ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}


def _worker_start() -> None:
    """In each local worker: die with the parent, one thread per numeric library (set before any
    of them loads), and whatever a simulator prints to stdout goes to stderr, so the command's
    output stays clean."""
    _die_with_parent()
    os.environ.update(_ONE_THREAD)
    os.dup2(2, 1)


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent() -> None:
    """Have the kernel kill this process when its parent dies, however it dies (kill -9
    included: a pool worker would otherwise wait for work forever, and keep the resource
    tracker alive with it). Linux only; elsewhere a worker outlives a killed parent."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:  # it died before prctl took effect
        os._exit(1)


class Engine:
    """An executor plus how many tasks it runs at once."""

    kind: str = ""
    executor: Executor
    capacity: int

    def recover(self) -> None:
        """Make the executor usable again after a worker crash or hang."""

    def close(self) -> None:
        self.executor.shutdown(wait=True)

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LocalEngine(Engine):
    """A spawn-context process pool of `workers` processes."""

    kind = "local"

    def __init__(self, workers: int | None = None) -> None:
        self.capacity = default_workers() if workers is None else workers
        self.executor = self._pool()

    def _pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.capacity,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_worker_start,
        )

    def recover(self) -> None:
        """Kill every worker of the current pool (running tasks cannot be cancelled otherwise)
        and start a fresh pool."""
        pool = self.executor
        for process in list(getattr(pool, "_processes", {}).values()):
            process.kill()
        pool.shutdown(wait=True, cancel_futures=True)
        self.executor = self._pool()

    def close(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)


class _CallingExecutor(Executor):
    """Runs each task in the calling thread as it is submitted (so a worker's alarm-based time
    limit works here too when the caller is the main thread) and returns its finished future."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:
            future.set_exception(error)
        return future


class InlineEngine(Engine):
    """This process, one task at a time: no start-up, no pickling, no hand-off."""

    kind = "inline"

    def __init__(self) -> None:
        self.executor = _CallingExecutor()
        self.capacity = 1


class DaskEngine(Engine):
    """A Dask distributed client; a loopback LocalCluster of `workers` when no address is given."""

    kind = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise CegisError("--executor dask needs the 'distributed' package") from None
        self._cluster: Any = None
        try:
            if scheduler is None:
                self._cluster = LocalCluster(
                    n_workers=default_workers() if workers is None else workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                )
                self.client = Client(self._cluster)
            else:
                self.client = Client(scheduler, timeout="10s")
        except (OSError, ValueError, TypeError) as error:  # unreachable, or a malformed address
            where = "start a local Dask cluster" if scheduler is None else f"reach {scheduler!r}"
            raise CegisError(f"--executor dask: cannot {where}: {error}") from None
        threads = self.client.nthreads()
        crowded = sorted(w for w, n in threads.items() if n > 1)
        if crowded:
            self.close()
            raise CegisError(
                f"Dask worker {crowded[0]} runs {threads[crowded[0]]} threads; start workers with "
                "--nthreads 1 (an episode owns its process's simulator client)"
            )
        self.executor = self.client.get_executor(pure=False)
        self.capacity = max(1, sum(threads.values()))

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def open_engine(kind: str, workers: int | None = None, scheduler: str | None = None) -> Engine:
    """The engine `kind` ("local", "dask" or "inline")."""
    if kind == "inline":
        return InlineEngine()
    if kind == "local":
        if scheduler is not None:
            raise CegisError("--scheduler needs --executor dask")
        return LocalEngine(workers)
    if kind == "dask":
        return DaskEngine(scheduler, workers)
    raise CegisError(f"unknown executor {kind!r}; choose local, dask or inline")
