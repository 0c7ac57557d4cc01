"""The claims' verdict rules live in :mod:`assc_verify.study.claims`; this name stays for existing imports."""

from assc_verify.study.claims import (  # noqa: F401
    CONFIRMED,
    NOT_CHECKABLE,
    REFUTED,
    VERDICTS,
    Claim,
    model_claims,
    parameter_claims,
    simulation_claims,
    stability_claims,
    trajectory_claims,
)
