"""Claims as functions of the assumed values, and the sweep that re-judges them.

- :mod:`~assc_verify.study.assumptions`: every assumed value with its plausible range; :class:`Inputs`.
- :mod:`~assc_verify.study.claims`: the verdict rules (one function per section of the report).
- :mod:`~assc_verify.study.simulation`, :mod:`~assc_verify.study.model`, :mod:`~assc_verify.study.stability`:
  the computations behind the claims, as pure functions of an :class:`Inputs`.
- :mod:`~assc_verify.study.registry`: which claims a sweep can re-judge; your own with ``register_group``.
- :mod:`~assc_verify.study.sweep`: :func:`sweep`, on Dask.
"""

from assc_verify.study.assumptions import Assumption, Inputs, assumptions
from assc_verify.study.registry import ClaimGroup, groups, register_group
from assc_verify.study.sweep import SweepResult, sweep

__all__ = ["Assumption", "ClaimGroup", "Inputs", "SweepResult", "assumptions", "groups", "register_group", "sweep"]
