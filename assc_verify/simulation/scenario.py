"""The paper's simulation scenario (Sec. 3.1) and its options, with units and provenance.

Defaults (docs/assumptions.md, "Scenario"): 50 s, logged every 0.01 s (the paper's "sampling
time", read as the logging interval of a continuous-time simulation);
disturbance each joint uniform in [-0.5, 0.5] N m, redrawn every 0.01 s from
a seeded generator; at t = 30 s every moving link's mass and inertia
doubles, which doubles kappa1..kappa7 exactly (friction unchanged);
phi(0) = (0.01, 0.01, 0.01) rad, dphi(0) = 0.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import OptionError, ResourceError
from assc_verify.params import Plausible, param_field, register_bundle

Array = NDArray[np.float64]
DISTURBANCES = ("uniform", "sine", "none")
MAX_STEPS_PER_LOG = 100_000
"""RK4 steps per logging interval the compiled loop may unroll."""
MAX_LOGS = 5_000_000
"""Logged samples a run may hold (~400 B each, a few times that with the metrics' copies: a few GiB)."""
BYTES_PER_LOG = 400
"""Result bytes per logged sample (state, signals, disturbance; float64)."""
MAX_STEPS = 1_000_000_000
"""RK4 steps a run may take (~640,000 steps/s on the fast engine: about half an hour)."""


MAX_ANGLE = 1e3
"""[rad] the largest |phi0| entry a scenario takes (160 turns)."""


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run.  Floats carry unit and provenance; see :func:`scenario_rows`."""

    duration: float = param_field(50.0, "s", "paper", "Sec. 3.1", "simulated time")
    step: float = param_field(
        2e-4,
        "s",
        "assumed",
        "RK4 limit 2.8e-4 s; step study; docs/assumptions.md#scenario",
        "RK4 step",
        plausible=Plausible(1e-4, 2.5e-4, "log", "below RK4's stability limit; the step study covers it", swept=False),
    )
    log_interval: float = param_field(0.01, "s", "paper", "Sec. 3.1 'sampling time'", "logging interval")
    disturbance_amplitude: float = param_field(0.5, "N m", "paper", "Sec. 3.1", "tau_d in [-a, a] per joint")
    disturbance_interval: float = param_field(
        0.01,
        "s",
        "assumed",
        "docs/assumptions.md#scenario",
        "uniform tau_d redrawn every",
        plausible=Plausible(0.001, 0.1, "log", "from five RK4 steps to ten sampling times of 0.01 s"),
    )
    sine_frequency: float = param_field(
        0.5,
        "Hz",
        "assumed",
        "docs/assumptions.md#scenario",
        "frequency of the sine disturbance",
        plausible=Plausible(
            0.1, 2.0, "log", "slow to fast against the 0.1 Hz reference; the default scenario has none"
        ),
    )
    load_time: float = param_field(30.0, "s", "paper", "Sec. 3.1", "time of the load change")
    load_factor: float = param_field(2.0, "1", "paper", "Sec. 3.1", "factor on kappa1..kappa7 after the change")
    convergence_time: float = param_field(
        10.0,
        "s",
        "assumed",
        "docs/assumptions.md#scenario",
        "metrics 'after convergence' from",
        plausible=Plausible(
            5.0, 20.0, "linear", "the paper's figures settle within a few seconds; before the 30 s load"
        ),
    )
    chattering_cutoff: float = param_field(
        5.0,
        "Hz",
        "assumed",
        "docs/assumptions.md#scenario",
        "torque energy above this counts",
        plausible=Plausible(2.0, 20.0, "log", "well above the 0.1 Hz reference, below the 50 Hz logging Nyquist"),
    )
    divergence_rate: float = param_field(
        1e3,
        "rad/s",
        "assumed",
        "docs/assumptions.md#scenario",
        "a run diverges past this |dphi|",
        plausible=Plausible(1e2, 1e4, "log", "far beyond any tracked rate; only flags a blown-up run", swept=False),
    )
    disturbance: str = "uniform"
    seed: int = 0
    control_period: float | None = None
    torque_limit: float | None = None
    quantization: float | None = None
    phi0: tuple[float, ...] = (0.01, 0.01, 0.01)
    elbow: str = "up"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.metadata:
                v = getattr(self, f.name)
                if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                    raise OptionError(f.name, v, "must be a finite number")
                if v <= 0 and f.name not in ("load_time",):
                    raise OptionError(f.name, v, f"must be > 0 [{f.metadata['unit']}]")
        if self.disturbance not in DISTURBANCES:
            raise OptionError("disturbance", self.disturbance, f"must be one of {', '.join(DISTURBANCES)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise OptionError("seed", self.seed, "must be an integer >= 0")
        if self.log_interval > self.duration * (1 + 1e-12):
            raise OptionError(
                "log_interval", self.log_interval, f"is longer than the run (duration {self.duration:g} s)"
            )
        ratio = self.log_interval / self.step
        logs = self.duration / self.log_interval
        if ratio < 1 - 1e-9:  # the sample to blame: shorter than the step it is logged from
            raise OptionError(
                "log_interval", self.log_interval, f"is shorter than the integration step {self.step:g} s"
            )
        # resource limits first, on the floats (a huge ratio may not even round to an integer)
        if ratio > MAX_STEPS_PER_LOG + 0.5:
            raise ResourceError(
                "step",
                self.step,
                f"gives {ratio:.3g} RK4 steps per logging interval; at most {MAX_STEPS_PER_LOG:,} "
                f"(the compiled loop unrolls them), so the step must be >= {self.log_interval / MAX_STEPS_PER_LOG:g} s",
            )
        if logs + 1 > MAX_LOGS + 0.5:
            changed = self.log_interval != _DEFAULT_LOG_INTERVAL  # blame the value the caller changed
            raise ResourceError(
                "log_interval" if changed else "duration",
                self.log_interval if changed else self.duration,
                f"gives {logs + 1:.3g} logged samples; at most {MAX_LOGS:,} (about "
                f"{MAX_LOGS * BYTES_PER_LOG / 2**30:.0f} GiB of results; use a longer logging interval)",
            )
        if logs * ratio > MAX_STEPS * (1 + 1e-9):
            raise ResourceError(
                "duration",
                self.duration,
                f"needs {logs * ratio:.3g} RK4 steps; at most {MAX_STEPS:.0e} (about half an hour of integration "
                "on the fast engine); shorten the run or lengthen the step",
            )
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            if self.log_interval != _DEFAULT_LOG_INTERVAL:  # blame the value the caller changed
                raise OptionError("log_interval", self.log_interval, f"must be a multiple of the step {self.step:g} s")
            raise OptionError("step", self.step, f"must divide the logging interval {self.log_interval:g} s")
        if abs(logs - round(logs)) > 1e-9 * max(1.0, logs):
            raise OptionError(
                "duration",
                self.duration,
                f"must be a whole number of logging intervals ({self.log_interval:g} s); "
                f"{math.floor(logs) * self.log_interval:g} or {math.ceil(logs) * self.log_interval:g} s would do",
            )
        for name in ("control_period", "torque_limit", "quantization"):
            v = getattr(self, name)
            if v is not None and not (_is_real(v) and math.isfinite(v) and v > 0):
                raise OptionError(name, v, "must be a finite number > 0 (or None)")
        phi0 = np.asarray(self.phi0, dtype=object)
        if phi0.ndim != 1 or phi0.size == 0 or not all(_is_real(x) and math.isfinite(x) for x in phi0):
            raise OptionError("phi0", self.phi0, "must be finite angles [rad], one per joint")
        if max(abs(float(x)) for x in phi0) > MAX_ANGLE:
            raise OptionError(
                "phi0", self.phi0, f"is no start state: an angle above {MAX_ANGLE:g} rad in magnitude (the error "
                "terms and their squares lose every digit, or overflow)"
            )  # fmt: skip
        if self.control_period is not None:
            r = self.control_period / self.step
            if not math.isfinite(r) or abs(r - round(r)) > 1e-9 * max(1.0, r) or round(r) < 1:
                raise OptionError(
                    "control_period", self.control_period, f"must be a multiple of the step {self.step} s"
                )
        if self.elbow not in ("up", "down"):
            raise OptionError("elbow", self.elbow, "must be 'up' or 'down'")

    @property
    def steps_per_log(self) -> int:
        """Integration steps between two logged samples (log_interval / step, rounded)."""
        return int(round(self.log_interval / self.step))

    @property
    def n_logs(self) -> int:
        """Logged samples, including t = 0."""
        return int(round(self.duration / self.log_interval)) + 1

    def disturbance_table(self, n: int = 3) -> Array:
        """tau_d per log interval, (n_logs, n) [N m], in the model's coordinates (same numbers for every engine).

        ``uniform``: a seeded draw, held over ``disturbance_interval`` (a multiple
        of the log interval is assumed; it is rounded to one).  ``sine``:
        a sin(2 pi f t + 2 pi i / n) on joint i, sampled at the start of each interval.
        n is 3 for the paper's robot; other robots draw n per interval from the same seed.
        """
        N = self.n_logs
        t = np.arange(N) * self.log_interval
        if self.disturbance == "none":
            return np.zeros((N, n))
        a = self.disturbance_amplitude
        if self.disturbance == "sine":
            return a * np.sin(2 * np.pi * self.sine_frequency * t[:, None] + 2 * np.pi * np.arange(n) / n)
        hold = max(1, int(round(self.disturbance_interval / self.log_interval)))
        draws = np.random.default_rng(self.seed).uniform(-a, a, (N // hold + 1, n))
        return draws[np.arange(N) // hold]


_DEFAULT_LOG_INTERVAL = 0.01


def _is_real(v: object) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


register_bundle("scenario", Scenario, "scenario (Sec. 3.1)", rank=40)
