"""The robustness sweep: the claims re-judged over the plausible ranges of the assumed values they read.

- :mod:`~assc_verify.robustness.design`: the seeded space-filling design.
- :mod:`~assc_verify.robustness.tasks`: one task (a part of the paper judged at one point), its key and its
  stored result.
- :mod:`~assc_verify.robustness.sensitivity`: what the sweep says about each claim.
- :mod:`~assc_verify.robustness.sweep`: :func:`sweep`, on Dask.
"""

from assc_verify.robustness.sweep import SweepResult, sweep

__all__ = ["SweepResult", "sweep"]
