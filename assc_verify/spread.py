"""The spread of a margin over seeds: a percentile bootstrap of the seeds, every resample at once.

The claims that compare numbers measured over several seeds (disturbance seeds in the simulation, warm-start
seeds in the emulated experiment, the long-horizon runs) judge their margin against its interval here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

SEED_RESAMPLES = 2000
"""Bootstrap resamples of the disturbance seeds for a margin's interval."""


def seed_interval(margins_of: Callable[[Any], Any], n: int, seed: int = 0) -> tuple[float, float] | None:
    """The 95 % percentile-bootstrap interval of a margin over ``n`` disturbance seeds: ``margins_of(idx)`` gives
    the margin of each resample at once, ``idx`` an integer array of shape (resamples, n) of seed indices (with
    repeats); None below 3 seeds, where a bootstrap says nothing."""
    if n < 3:
        return None
    import numpy as np

    idx = np.random.default_rng(seed).integers(0, n, (SEED_RESAMPLES, n))
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = np.asarray(margins_of(idx), dtype=float)
    boot = boot[np.isfinite(boot)]
    if boot.size < SEED_RESAMPLES // 2:
        return None
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(lo), float(hi)


def seed_means(rows: Any, idx: Any) -> Any:
    """The mean of ``rows`` (one row of numbers, or one number, per seed) over the seeds ``idx`` of each resample
    (integer indices into the rows, repeats allowed; the last axis of ``idx`` is a resample's seeds): an array of
    shape ``idx.shape[:-1]`` plus a row's shape.  A single row stands for every seed (a run no seed changes)."""
    import numpy as np

    rows = np.asarray(rows, dtype=float)
    idx = np.asarray(idx, dtype=int)
    if len(rows) == 1:
        idx = np.zeros_like(idx)
    return rows[idx].mean(axis=idx.ndim - 1)
