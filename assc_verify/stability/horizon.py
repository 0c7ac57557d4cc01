"""The weights and the approximation error over a long horizon: does the adaptation law (11) keep them bounded in
practice, beyond the paper's 50 s?

ASSC runs the paper's scenario (its disturbance, its load change at 30 s, the circle of eq. (19) repeated) for
``duration`` seconds on the fast engine, once per disturbance seed.  Along each run:

* ||W_hat||_F against time, and its drift: the least-squares slope of ||W_hat||_F over the time after ``start``,
  per 100 s;
* ||psi - psi_hat||, the network's approximation error, with psi of eq. (4) from the plant's parameters
  (:func:`assc_verify.simulation.metrics.psi_true`);
* the late window's levels against the early window's: the largest ||W_hat||_F and ||psi - psi_hat|| over the
  last ``window`` seconds against those over the ``window`` seconds from ``start``.

The means over the seeds come with a 95 % percentile-bootstrap interval over them
(:func:`assc_verify.spread.seed_interval`'s resampling, here on the seeds' own numbers).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify._check import integer, real_number, seed_list
from assc_verify.errors import OptionError
from assc_verify.robot import Robot

Array = NDArray[np.float64]

DURATION = 1000.0
"""The report's horizon [s]: twenty circles of eq. (19).  10,000 s costs about 90 s per seed on this library's
fast engine, so the report stops at 1,000 s; :func:`long_horizon` takes any duration."""
START = 100.0
"""Where the drift's fit and the early window start [s]: well after the load change at 30 s."""
WINDOW = 100.0
"""The length of the early and the late windows [s]."""
SAMPLE = 1.0
"""The interval at which the curves are kept for the figure and the JSON [s]."""


@dataclass(frozen=True)
class SeedHorizon:
    """One seed's run: the curves at ``SAMPLE`` intervals and its numbers.

    Attributes:
        seed: the disturbance seed.
        t: [s]; weight_norm: ||W_hat||_F; approximation: ||psi - psi_hat|| [N m] (the max over each interval).
        drift_per_100s: slope of ||W_hat||_F after ``start`` [1/(100 s)].
        weights_early, weights_late: the largest ||W_hat||_F in the early and in the late window.
        approx_early, approx_late: the largest ||psi - psi_hat|| in the early and in the late window [N m].
        diverged: the run diverged (its numbers are then inf).
        wall_s: the run's and its measurements' wall time [s].
    """

    seed: int
    t: list[float]
    weight_norm: list[float]
    approximation: list[float]
    drift_per_100s: float
    weights_early: float
    weights_late: float
    approx_early: float
    approx_late: float
    diverged: bool
    wall_s: float = 0.0


@dataclass(frozen=True)
class LongHorizon:
    """ASSC's weights and approximation error over a long horizon, per seed and over the seeds.

    Attributes:
        duration, start, window: [s].
        seeds: one :class:`SeedHorizon` per disturbance seed.
        drift_mean: the seeds' mean drift of ||W_hat||_F per 100 s; drift_interval: its 95 % bootstrap interval
            over the seeds (None below 3 seeds).
        wall_time_s: [s].
    """

    duration: float
    start: float
    window: float
    seeds: tuple[SeedHorizon, ...]
    drift_mean: float
    drift_interval: tuple[float, float] | None
    wall_time_s: float

    def per_seed(self) -> Array:
        """(weights_early, weights_late, approx_early, approx_late) per seed, (seeds, 4)."""
        return np.array([[s.weights_early, s.weights_late, s.approx_early, s.approx_late] for s in self.seeds])

    def to_dict(self) -> dict[str, Any]:
        """The long run as results.json writes it."""
        return {
            "duration_s": self.duration,
            "start_s": self.start,
            "window_s": self.window,
            "drift_per_100s_mean": self.drift_mean,
            "drift_per_100s_interval": None if self.drift_interval is None else list(self.drift_interval),
            "seeds": [asdict(s) for s in self.seeds],
            "wall_time_s": self.wall_time_s,
        }


def _bootstrap_mean(x: Array, seed: int = 0) -> tuple[float, float] | None:
    from assc_verify.spread import seed_interval, seed_means

    return seed_interval(lambda idx: seed_means(x, idx), len(x), seed)


def seed_horizon(
    seed: int, duration: float = DURATION, start: float = START, window: float = WINDOW, *, robot: Robot
) -> SeedHorizon:
    """One seed's ASSC run on ``robot`` and its numbers (the report runs each seed as a job of its own)."""
    from assc_verify.control import make_controller
    from assc_verify.simulation.metrics import psi_true
    from assc_verify.simulation.run import simulate
    from assc_verify.simulation.scenario import Scenario

    t0 = time.perf_counter()
    ctrl = make_controller("assc")
    run = simulate(ctrl, Scenario(duration=duration, seed=seed), robot=robot)
    res = run.result
    t = res.t
    wn = np.linalg.norm(res.W, axis=1)
    psi = psi_true(res, ctrl.gains.L2, robot=robot)
    assert psi is not None  # ASSC logs z, dz
    approx = np.linalg.norm(psi - res.signals["psi_hat"], axis=1)
    fit = t >= start
    early = (t >= start) & (t < start + window)
    late = t >= t[-1] - window
    diverged = bool(res.diverged) or not (fit.any() and early.any() and late.any())
    if diverged:
        inf = float("inf")
        return SeedHorizon(seed, [], [], [], inf, inf, inf, inf, inf, True, time.perf_counter() - t0)
    slope = float(np.polyfit(t[fit], wn[fit], 1)[0]) * 100.0
    # the curves at SAMPLE intervals: the value at each mark of the weights, the max over it of the error
    step = max(int(round(SAMPLE / float(np.median(np.diff(t))))), 1)
    marks = np.arange(0, t.size, step)
    peaks = np.maximum.reduceat(approx, marks)
    return SeedHorizon(
        seed,
        t[marks].tolist(),
        wn[marks].tolist(),
        peaks.tolist(),
        slope,
        float(wn[early].max()),
        float(wn[late].max()),
        float(approx[early].max()),
        float(approx[late].max()),
        False,
        time.perf_counter() - t0,
    )


def long_horizon(
    duration: float = DURATION,
    seeds: Sequence[int] = range(4),
    *,
    start: float = START,
    window: float = WINDOW,
    workers: int | None = None,
    robot: Robot,
) -> LongHorizon:
    """ASSC on the paper's scenario on ``robot`` for ``duration`` seconds, once per disturbance seed (see the module
    docstring).

    Args:
        duration: the horizon [s], at least ``start`` plus two windows.
        seeds: the disturbance seeds.
        start: where the drift's fit and the early window start [s].
        window: the windows' length [s].
        workers: processes the seeds are spread over (default: the machine's cores, at most the seeds).
        robot: the robot (pickled to the worker processes).

    Raises:
        OptionError: a horizon too short for the windows, no seed, or bad numbers (each named).
    """
    import functools

    from assc_verify._workers import WorkerPool, default_workers

    duration = real_number("duration", duration)
    start = real_number("start", start)
    window = real_number("window", window)
    seeds = seed_list(seeds)
    if start < 0 or window <= 0:
        raise OptionError("window", (start, window), "needs start >= 0 s and a window > 0 s")
    if duration < start + 2 * window:
        raise OptionError("duration", duration, f"must be at least start + 2 windows = {start + 2 * window:g} s")
    n = min(len(seeds), integer("workers", workers, 1, 1024) if workers is not None else default_workers())
    t0 = time.perf_counter()
    k = len(seeds)
    with WorkerPool(n) as pool:
        runs = pool.map(functools.partial(seed_horizon, robot=robot), seeds, [duration] * k, [start] * k, [window] * k)
    return assemble(runs, duration, start, window, time.perf_counter() - t0)


def assemble(
    runs: Sequence[SeedHorizon], duration: float, start: float = START, window: float = WINDOW, wall: float = 0.0
) -> LongHorizon:
    """The horizon of the seeds' runs (:func:`seed_horizon`), with the drift's mean and its interval over them;
    ``wall`` defaults to the runs' own wall times added up."""
    drifts = np.array([r.drift_per_100s for r in runs])
    return LongHorizon(
        duration,
        start,
        window,
        tuple(runs),
        float(drifts.mean()),
        _bootstrap_mean(drifts) if np.all(np.isfinite(drifts)) else None,
        wall or float(sum(r.wall_s for r in runs)),
    )
