"""One way to get a Dask client: an embedded LocalCluster, or a running cluster's scheduler.

Both the robustness sweep and the batch of seeded runs use it, so they share the machinery (and its
behaviour when a worker dies: the nanny replaces it and the scheduler runs its tasks again).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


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
    from dask.distributed import Client, LocalCluster

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers or (os.cpu_count() or 1),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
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
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
