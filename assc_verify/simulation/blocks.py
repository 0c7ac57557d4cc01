"""Stepping a compiled closed loop through a run, block by block, and stopping where it diverges.

The compiled engine (:mod:`assc_verify.simulation.compiled_engine`) builds
a function of one form, and so does the emulated experiment's digital loop
(:mod:`assc_verify.experiment.loop`): ``block(X, ...) -> (Xs, O)`` for ``BLOCK``
logging intervals at once (``mapaccum``), where ``Xs[:, j]`` is the state after
interval j and ``O[:, j]`` the logged signals at its start.  :func:`integrate_blocks`
drives either over a run: it is the one loop of every compiled run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import SampleMap

Array = NDArray[np.float64]
BLOCK = 100
"""Logging intervals per compiled call."""


@dataclass(frozen=True)
class BlockRun:
    """The logged part of a run.

    Attributes:
        states: (N, nx) state at each logged time (the time is the last entry).
        obs: (N, no) logged signals.
        diverged_at: time of the first logged state that is not finite or too fast [s], or None.
        bad_state: that state without its time, or None.
    """

    states: Array
    obs: Array
    diverged_at: float | None
    bad_state: Array | None


def integrate_blocks(
    block: Any,
    X: Array,
    n_logs: int,
    inputs: Callable[[int], tuple[Any, ...]],
    n_obs: int,
    log_interval: float,
    rates: slice,
    divergence_rate: float,
    finite: slice = slice(None),
    observe_last: Callable[[Array], Array] | None = None,
) -> BlockRun:
    """Run ``n_logs`` logging intervals from state X; stop at the first state with |rate| > divergence_rate.

    The last block may reach past the run's end: its inputs are padded by ``inputs`` and what it computes
    there is dropped (one compiled function per loop, not a second one for single intervals).

    Args:
        block: the compiled function (module docstring), called as ``block(X, *inputs(i))``.
        X: initial state (its last entry a clock: the time, or a count of periods).
        n_logs: logging intervals (the logged samples: the state at the start of each).
        inputs: ``inputs(i)`` gives the block's inputs after X for the ``BLOCK`` logging intervals from
            interval i (padded past ``n_logs``).
        n_obs: rows of the logged signals.
        log_interval: [s].
        rates: where the joint rates sit in the state.
        divergence_rate: [rad/s].
        finite: the part of the state that must stay finite (default all of it).
        observe_last: the logged signals at a state, (n_obs,): where only the run's last sample is left
            (the state after it lies outside the run), its signals come from this instead of a whole block.
    """
    states = np.full((n_logs, X.size), np.nan)
    obs = np.full((n_logs, n_obs), np.nan)
    # through SampleMap: a block's call moves about 7,000 numbers, which CasADi's Python call would convert
    # one by one (about 8 % of a compiled run)
    run_block = SampleMap(block, 1)
    i = 0
    while i < n_logs:
        k = min(BLOCK, n_logs - i)
        if k == 1 and observe_last is not None:
            states[i], obs[i] = X, observe_last(X)
            break
        Xs, O = (out[0] for out in run_block(X, *inputs(i)))
        obs[i : i + k] = O.T[:k]
        states[i] = X
        nxt = Xs.T[:k]
        end = min(i + k, n_logs - 1)
        states[i + 1 : end + 1] = nxt[: end - i]
        bad = ~np.all(np.isfinite(nxt[:, finite]), axis=1) | (np.abs(nxt[:, rates]).max(axis=1) > divergence_rate)
        if bad[: end - i].any():
            j = int(np.argmax(bad))
            n_ok = i + j + 1
            return BlockRun(states[:n_ok], obs[:n_ok], n_ok * log_interval, nxt[j, :-1])
        X = nxt[k - 1]
        i += k
    return BlockRun(states, obs, None, None)


def channels(obs: Array, layout: Sequence[tuple[str, int]]) -> dict[str, Array]:
    """The logged rows split into named channels, in ``layout``'s order: (N, rows) each, (N,) for one row."""
    out, a = {}, 0
    for key, rows in layout:
        out[key] = obs[:, a : a + rows] if rows > 1 else obs[:, a]
        a += rows
    return out
