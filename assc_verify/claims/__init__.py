"""The claims of the paper: one module per part of it, each claim declared once with its rule.

- :mod:`~assc_verify.claims.core`: :class:`ClaimSpec` (a claim's declaration), :class:`Part` (the claims judged
  from one computation), :class:`Judgement` (a rule's verdict and margin), :class:`Claim` (a judged row).
- :mod:`~assc_verify.claims.model`, :mod:`~assc_verify.claims.parameters`, :mod:`~assc_verify.claims.trajectory`,
  :mod:`~assc_verify.claims.simulation`, :mod:`~assc_verify.claims.stability`,
  :mod:`~assc_verify.claims.experiment`, :mod:`~assc_verify.claims.embedded`: each part's Evidence, its
  ``evidence(inputs, robot)`` and its claims, asked of the paper's robot or of another (``robot``).
- :mod:`~assc_verify.claims.assumptions`: every assumed value with its plausible range; :class:`Inputs`.
- :mod:`~assc_verify.claims.rules`: the thresholds inside the rules.
- :mod:`~assc_verify.claims.registry`: every part; your own with :func:`register_part`.

The robustness sweep that re-judges them is :mod:`assc_verify.robustness`.
"""

from assc_verify.claims.assumptions import Assumption, Inputs, assumptions
from assc_verify.claims.core import (
    CONFIRMED,
    NOT_CHECKABLE,
    REFUTED,
    VERDICTS,
    Claim,
    ClaimSpec,
    Judgement,
    Part,
)
from assc_verify.claims.registry import parts, register_part, spec, unregister_part
from assc_verify.claims.rules import ClaimRules

__all__ = [
    "CONFIRMED",
    "NOT_CHECKABLE",
    "REFUTED",
    "VERDICTS",
    "Assumption",
    "Claim",
    "ClaimRules",
    "ClaimSpec",
    "Inputs",
    "Judgement",
    "Part",
    "assumptions",
    "parts",
    "register_part",
    "spec",
    "unregister_part",
]
