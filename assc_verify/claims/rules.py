"""The thresholds inside the claims' decision rules.

The paper's words ("converge quickly", "significantly eliminated") carry no numbers; the library reads
them with the thresholds below.  Each threshold is an assumption like any other, with a plausible range,
so the robustness sweep can say whether a verdict rests on it.
"""

from __future__ import annotations

from dataclasses import dataclass

from assc_verify.params import Plausible, param_field, register_bundle, validate_bundle


@dataclass(frozen=True)
class ClaimRules:
    """Thresholds of the simulation claims' rules (see :func:`assc_verify.claims.simulation`)."""

    weights_band: float = param_field(
        0.10,
        "1",
        "assumed",
        "docs/assumptions.md#claim-rules",
        "'the weights converge': within this share of their mean, and staying there",
        plausible=Plausible(0.05, 0.2, "linear", "a tight to a loose reading of 'converge'"),
    )
    settle_threshold: float = param_field(
        0.01,
        "rad",
        "assumed",
        "docs/assumptions.md#claim-rules",
        "'converges faster': time after which ||e|| stays below this",
        plausible=Plausible(
            0.005, 0.02, "log", "above the converged errors (about 1e-3 rad), far below the initial one (about 1 rad)"
        ),
    )
    load_ratio: float = param_field(
        2.0,
        "1",
        "assumed",
        "docs/assumptions.md#claim-rules",
        "'ensures the tracking performance' after the load change: error at most this times before",
        plausible=Plausible(1.5, 3.0, "linear", "a strict to a lenient reading of 'ensure'"),
    )
    chattering_ratio: float = param_field(
        0.5,
        "1",
        "assumed",
        "docs/assumptions.md#claim-rules",
        "'significantly eliminated': ASSC's chattering measures at most this share of ASC's",
        plausible=Plausible(0.3, 0.7, "linear", "'significantly' read from a 70 % to a 30 % reduction"),
    )

    horizon_growth: float = param_field(
        1.5,
        "1",
        "assumed",
        "docs/assumptions.md#claim-rules",
        "'ultimately bounded in practice': the weights' and the approximation error's largest values over the "
        "last 100 s of a long run at most this times those over the 100 s from 100 s on",
        plausible=Plausible(1.2, 3.0, "linear", "a strict to a lenient reading of 'bounded' over twenty circles"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


register_bundle("rules", ClaimRules, "claim rules", rank=70)
