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
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from typing import Any

from assc_verify._workers import start_method

SCHEDULER_TIMEOUT_S = 10.0
"""How long a scheduler may take to answer the first call [s]: a scheduler on a network answers within a
fraction of a second; a server that accepts and never answers is refused after this."""
SCHEDULER_SCHEMES = ("tcp", "tls")
"""The address schemes of a ``dask scheduler`` that the sweep can reach from another machine."""


def check_address(address: Any) -> None:
    """Refuse, in one line, a scheduler address that is malformed, of a scheme the sweep cannot reach or without
    a host (no network: what can be said before any work, the output folder included, is begun).

    Raises:
        OptionError: malformed, of another scheme, or without a host.
    """
    from distributed.comm import parse_address

    from assc_verify.errors import OptionError

    if not isinstance(address, str) or "://" not in address:
        raise OptionError("scheduler", address, "expected tcp://HOST:PORT (the address 'dask scheduler' prints)")
    scheme, location = parse_address(address)
    if scheme not in SCHEDULER_SCHEMES:
        raise OptionError(
            "scheduler", address, f"unknown scheme {scheme!r}; expected {' or '.join(SCHEDULER_SCHEMES)}://HOST:PORT"
        )
    if not location.strip():
        raise OptionError("scheduler", address, f"has no host; expected {scheme}://HOST:PORT")


def check_scheduler(address: str) -> None:
    """Refuse, in one line, a scheduler address that is malformed, of an unknown scheme, unreachable, or whose
    far end does not answer Dask's identity call within :data:`SCHEDULER_TIMEOUT_S` (a server that never
    answers, or answers something else: Dask's own reader would otherwise wait for ever or try to allocate
    whatever length the bytes spell).

    Raises:
        OptionError: malformed or of another scheme.
        ResourceError: no Dask scheduler answers there.
    """
    import asyncio

    from distributed.comm import connect

    from assc_verify.errors import ResourceError

    check_address(address)

    async def identity() -> Any:
        comm = await connect(address, timeout=SCHEDULER_TIMEOUT_S)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()

    def probe() -> Any:  # on a thread of its own: the caller may be inside an event loop (a notebook)
        return asyncio.run(asyncio.wait_for(identity(), SCHEDULER_TIMEOUT_S))

    try:
        with ThreadPoolExecutor(1) as pool:
            answer = pool.submit(probe).result()
    except (asyncio.TimeoutError, TimeoutError):
        raise ResourceError(
            "scheduler", address, f"did not answer within {SCHEDULER_TIMEOUT_S:g} s (is it a Dask scheduler?)"
        ) from None
    except Exception as exc:  # noqa: BLE001 - refused, reset, or bytes that are not Dask's protocol
        raise ResourceError("scheduler", address, f"no Dask scheduler answers there ({type(exc).__name__})") from None
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise ResourceError("scheduler", address, "answered, but not as a Dask scheduler")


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
                    # the workers' log says nothing the sweep does not report itself, and when the command is
                    # stopped (Ctrl-C, SIGTERM) their heartbeats to the closing scheduler would log tracebacks
                    silence_logs=logging.CRITICAL,
                )
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        client, where = Client(cluster), "local"
    else:
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
        except Exception as exc:  # noqa: BLE001 - whatever the far end did, it is not a scheduler we can use
            from assc_verify.errors import ResourceError

            raise ResourceError("scheduler", scheduler, f"cannot connect: {type(exc).__name__}: {exc}") from exc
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
