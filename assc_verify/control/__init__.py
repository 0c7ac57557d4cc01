"""Controllers: the RBF network, the fuzzy gain, ASSC, ASC and baselines, and a user's own law (one registry,
:data:`CONTROLLERS`; :func:`register_controller`, :func:`load_controller`)."""

from assc_verify.control.fuzzy import FuzzyGain
from assc_verify.control.laws import (
    ASC,
    ASSC,
    BUILT_IN,
    CENTRES,
    CONTROLLERS,
    CTC,
    PDG,
    SMC,
    Controller,
    make_controller,
    rbf,
    register_controller,
)
from assc_verify.control.user import load_controller

__all__ = [
    "ASC",
    "ASSC",
    "BUILT_IN",
    "CENTRES",
    "CONTROLLERS",
    "CTC",
    "Controller",
    "FuzzyGain",
    "PDG",
    "SMC",
    "load_controller",
    "make_controller",
    "rbf",
    "register_controller",
]
