"""Ctrl-C during a solver that runs in C: the interrupt is noted and raised once the call returns.

IPOPT (through CasADi) polls for interrupts and, when it sees one, stops early and returns its
current iterate with the status ``User_Requested_Stop`` instead of raising, so a caller that does
not look would report an unconverged point as a result.  :func:`solve` runs one solver call with a
SIGINT handler that only records the signal, and raises :class:`KeyboardInterrupt` afterwards, for
an interrupt seen by either side.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

STOPPED = ("User_Requested_Stop", "USER_REQUESTED_STOP")


def solve(solver: Any, **kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Call a CasADi solver; returns (solution, stats).

    Raises:
        KeyboardInterrupt: SIGINT arrived during the call, or the solver reports it stopped on request.
    """
    hits: list[int] = []
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else None
    if main:
        signal.signal(signal.SIGINT, lambda signum, _frame: hits.append(signum))
    try:
        sol = solver(**kwargs)
    finally:
        if main:
            signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
    stats = solver.stats()
    if hits or stats.get("return_status") in STOPPED:
        raise KeyboardInterrupt
    return sol, stats
