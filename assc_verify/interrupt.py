"""Signals, told apart from code that raises as if it had received one.

* **Which signals arrived.** A user's law, candidate or module may raise ``KeyboardInterrupt`` itself (or
  ``Terminated``); that is its bug, bad input, while a real Ctrl-C or SIGTERM is the user's wish to stop.  The
  handlers here note each signal that arrives (:func:`note`, :func:`signalled`), so that the code that turns a
  user's exception into an error can let a real one through.
* **Ctrl-C during a solver that runs in C.** IPOPT (through CasADi) polls for interrupts and, when it sees
  one, stops early and returns its current iterate with the status ``User_Requested_Stop`` instead of raising,
  so a caller that does not look would report an unconverged point as a result.  :func:`solve` runs one solver
  call with a SIGINT handler that only records the signal, and raises :class:`KeyboardInterrupt` afterwards,
  for an interrupt seen by either side.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

STOPPED = ("User_Requested_Stop", "USER_REQUESTED_STOP")

_SEEN: set[int] = set()


def note(signum: int) -> None:
    """Record that the signal ``signum`` arrived in this process."""
    _SEEN.add(int(signum))


def signalled(*signums: int) -> bool:
    """Whether one of the signals (default SIGINT and SIGTERM) arrived since the last :func:`reset`."""
    return bool(_SEEN & set(signums or (signal.SIGINT, signal.SIGTERM)))


def reset() -> None:
    """Forget the signals seen (a new command starts)."""
    _SEEN.clear()


def genuine(exc: BaseException) -> bool:
    """``exc`` is a real signal's: a ``KeyboardInterrupt`` (``Terminated`` among them) while a signal arrived."""
    return isinstance(exc, KeyboardInterrupt) and signalled()


def interrupt_on_sigint() -> Any:
    """SIGINT noted, then raised as ``KeyboardInterrupt`` (Python's default, with the note); returns what restores
    the previous handler (nothing to restore outside the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum: int, frame: Any) -> None:
        note(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    return lambda: signal.signal(signal.SIGINT, previous)


def solve(solver: Any, **kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Call a CasADi solver; returns (solution, stats).

    Raises:
        KeyboardInterrupt: SIGINT arrived during the call, or the solver reports it stopped on request.
    """
    hits: list[int] = []
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else None
    if main:

        def record(signum: int, _frame: Any) -> None:
            hits.append(signum)
            note(signum)

        signal.signal(signal.SIGINT, record)
    try:
        sol = solver(**kwargs)
    finally:
        if main:
            signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
    stats = solver.stats()
    if hits or stats.get("return_status") in STOPPED:
        raise KeyboardInterrupt
    return sol, stats
