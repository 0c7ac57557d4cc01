"""One way to get a Dask client: an embedded LocalCluster, or a running cluster's scheduler.

Both the robustness sweep and the batch of seeded runs use it, so they share the machinery (and its
behaviour when a worker dies: the nanny replaces it and the scheduler runs its tasks again).
"""

from __future__ import annotations

import logging
import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from assc_verify._workers import start_method


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[tuple[Any, str]]:
    """A Dask client and where it computes (``"local"`` or the scheduler's address); closed on exit.

    Args:
        workers: worker processes of the local cluster (default: the machine's cores); each has one thread,
            as the compiled closed loops and Pinocchio are not meant to share an interpreter.
        scheduler: ``tcp://HOST:PORT`` of a running ``dask scheduler`` instead of a local cluster.

    Raises:
        ResourceError: the scheduler cannot be reached.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    cluster = None
    if scheduler is None:
        # Workers are forked, as a process pool on Linux would be: a script that calls the library
        # without an `if __name__ == "__main__":` guard then works (spawned workers would import the
        # script again, and start clusters of their own).
        method = start_method()
        # The workers leave Ctrl-C to this process (they inherit "ignore" from the fork), which stops
        # the cluster: one line from the command line, not a traceback from every worker.
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            with dask.config.set({"distributed.worker.multiprocessing-method": method}):
                cluster = LocalCluster(
                    n_workers=workers or (os.cpu_count() or 1),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",  # any free port: two sweeps at once do not collide
                    silence_logs=logging.ERROR,
                )
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        client, where = Client(cluster), "local"
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            from assc_verify.errors import ResourceError

            raise ResourceError("scheduler", scheduler, f"cannot connect: {exc}") from exc
        where = scheduler
    try:
        yield client, where
    except BaseException:  # Ctrl-C or an error: drop what is still queued before closing
        quiet = logging.getLogger("asyncio")  # the cancelled gathers' "exception never retrieved"
        level = quiet.level
        quiet.setLevel(logging.CRITICAL)
        try:
            client.close()
            if cluster is not None:
                cluster.close()
        finally:
            quiet.setLevel(level)
        raise
    client.close()
    if cluster is not None:
        cluster.close()
