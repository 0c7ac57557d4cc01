"""Stepping a compiled closed loop through a run, block by block, and stopping where it diverges.

The compiled engine (:mod:`assc_verify.simulation.compiled_engine`) builds two
functions of the same form: ``block(X, D, P) -> (Xs, O)`` for ``BLOCK``
logging intervals at once (``mapaccum``) and ``single(X, d, P)`` for one, where
``Xs[:, j]`` is the state after interval j and ``O[:, j]`` the logged signals at
its start.  :func:`integrate_blocks` drives them over the run.
"""

from __future__ import annotations

from collections.abc import Callable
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
        dist: (N, n) the disturbances used.
        diverged_at: time of the first logged state that is not finite or too fast [s], or None.
        bad_state: that state without its time, or None.
    """

    states: Array
    obs: Array
    dist: Array
    diverged_at: float | None
    bad_state: Array | None


def integrate_blocks(
    block: Any,
    single: Any,
    X: Array,
    dist: Array,
    P: Array,
    n_obs: int,
    log_interval: float,
    rates: slice,
    divergence_rate: float,
    extra: Callable[[int, int], Array] | None = None,
) -> BlockRun:
    """Run ``len(dist)`` logging intervals from state X; stop at the first state with |rate| > divergence_rate.

    Args:
        block, single: the compiled functions (module docstring).
        X: initial state (the time last).
        dist: (N, n) disturbance per logging interval.
        P: the parameter vector of the compiled functions.
        n_obs: rows of the logged signals.
        log_interval: [s].
        rates: where the joint rates sit in the state.
        divergence_rate: [rad/s].
        extra: for functions with a fourth input: ``extra(i, k)`` is its value for the k logging
            intervals from interval i (k is ``BLOCK`` or 1).
    """
    n_logs = dist.shape[0]
    states = np.full((n_logs, X.size), np.nan)
    obs = np.full((n_logs, n_obs), np.nan)
    # through SampleMap: a block's call moves about 7,000 numbers, which CasADi's Python call would convert
    # one by one (about 8 % of a fast-engine run)
    run_block, run_single = SampleMap(block, 1), SampleMap(single, 1)
    i = 0
    while i < n_logs:
        k = BLOCK if n_logs - i >= BLOCK else 1
        more = () if extra is None else (extra(i, k),)
        if k == BLOCK:
            Xs, O = (out[0] for out in run_block(X, dist[i : i + BLOCK].T, P, *more))
        else:
            Xs, O = (out[0].reshape(-1, 1) for out in run_single(X, dist[i], P, *more))  # one interval's column
        obs[i : i + k] = O.T
        states[i] = X
        nxt = Xs.T
        end = min(i + k, n_logs - 1)
        states[i + 1 : end + 1] = nxt[: end - i]
        bad = ~np.all(np.isfinite(nxt), axis=1) | (np.abs(nxt[:, rates]).max(axis=1) > divergence_rate)
        if bad[: end - i].any():
            j = int(np.argmax(bad))
            n_ok = i + j + 1
            return BlockRun(states[:n_ok], obs[:n_ok], dist[:n_ok], n_ok * log_interval, nxt[j, :-1])
        X = nxt[k - 1]
        i += k
    return BlockRun(states, obs, dist, None, None)
