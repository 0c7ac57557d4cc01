"""Worker processes for independent calls that cannot share one process.

IPOPT through CasADi is not safe to call from two threads of one interpreter (two threads solving at
once crash it), so independent solves go to worker processes.  :class:`WorkerPool` is a
``concurrent.futures.ProcessPoolExecutor`` started once and reused for many small batches, forked
where the platform allows it (as the report's jobs and the Dask workers are: a script needs no
``if __name__ == "__main__":`` guard), with Ctrl-C left to the calling process.  With one worker it
calls the function in this process, the same way and in the same order.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from types import TracebackType
from typing import Any


def default_workers() -> int:
    """Worker processes by default: the machine's cores, at most 2 (the report's jobs' critical path and
    the envelope's starts leave a third core idle most of the time)."""
    return max(1, min(2, os.cpu_count() or 1))


def start_method() -> str:
    """``fork`` where the platform has it (the workers inherit what is loaded, and scripts need no
    ``__main__`` guard), else ``spawn``."""
    return "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


def stop(pool: ProcessPoolExecutor) -> None:
    """Stop a pool after an error or Ctrl-C: drop its queue and terminate its workers instead of waiting
    for the calls they are running."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(timeout=2.0)
    for proc in procs:  # one still starting (its SIGTERM handler not yet the default) is killed
        if proc.is_alive():
            proc.kill()
            proc.join(timeout=2.0)
    # The pool's manager thread ends once its workers are gone and then closes its wake-up pipe; if the
    # interpreter exits meanwhile, concurrent.futures' exit handler writes to that pipe as it closes (EBADF
    # and a traceback on stderr). Waiting for the thread here closes the race.
    manager = getattr(pool, "_executor_manager_thread", None)
    if manager is not None:
        manager.join(timeout=5.0)


def worker_init() -> None:
    """What every worker process of the library runs first: Ctrl-C is left to the calling process, SIGTERM
    ends the worker at once (the pool's own stop sends it), and the worker ends itself within a fraction of a
    second if the calling process dies without stopping it (killed with SIGKILL, say), instead of running
    its call to the end as an orphan."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(1)

    threading.Thread(target=watch, name="assc-verify-parent-watch", daemon=True).start()


class WorkerPool:
    """``map`` over worker processes; use it as a context manager (the processes end on exit).

    Args:
        workers: processes; 1 (or fewer) runs everything in this process, and so does a daemonic process
            (a ``multiprocessing.Pool`` worker, say), which may not start processes of its own.
    """

    def __init__(self, workers: int) -> None:
        self.workers = max(1, int(workers))
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> WorkerPool:
        if self.workers > 1 and not multiprocessing.current_process().daemon:
            self._pool = ProcessPoolExecutor(
                self.workers, mp_context=multiprocessing.get_context(start_method()), initializer=worker_init
            )
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if self._pool is not None:
            pool, self._pool = self._pool, None
            if kind is not None:  # an error or Ctrl-C
                stop(pool)
                return
            try:
                pool.shutdown(wait=True)
            except BaseException:  # Ctrl-C or SIGTERM while waiting for the workers: stop them as above
                stop(pool)
                raise

    def map(self, fn: Callable[..., Any], *iterables: Iterable[Any]) -> list[Any]:
        """``[fn(*args) for args in zip(*iterables, strict=True)]``, in that order; a call's exception is
        raised here, and iterables of different lengths are refused (ValueError) before any call."""
        calls = list(zip(*iterables, strict=True))
        if self._pool is None:
            return [fn(*args) for args in calls]
        return list(self._pool.map(fn, *zip(*calls, strict=True))) if calls else []

    def first(self, fn: Callable[..., Any], calls: Sequence[tuple[Any, ...]], accept: Callable[[Any], bool]) -> Any:
        """The result of the first call (in completion order) that ``accept`` takes, or None if none does.

        At most ``workers`` calls run at a time, in the order given; none is started once one is accepted
        (calls still running then finish in the background and are dropped).  Which call is accepted can
        depend on timing; whether one is, does not.
        """
        if self._pool is None:
            for args in calls:
                out = fn(*args)
                if accept(out):
                    return out
            return None
        queue = list(calls)
        running: set[Future[Any]] = set()
        while queue or running:
            while queue and len(running) < self.workers:
                running.add(self._pool.submit(fn, *queue.pop(0)))
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for f in done:
                out = f.result()
                if accept(out):
                    return out
        return None
