"""The paper's eq. (18) behind the :class:`~assc_verify.dynamics.DynamicsModel` interface.

The formulas themselves are written once, in
:func:`assc_verify.robots.scorbot.closed_form.eq18_entries`; this adapter only gives
them the common interface (coordinates: the paper's absolute angles phi;
parameters: the (18,) vector :meth:`PaperParameters.as_vector`).  Its CasADi
terms take the cosines and sines of 2 phi2, 2 phi3 and phi3 - phi2 from those
of phi2 and phi3 (:func:`assc_verify.robots.scorbot.closed_form.identity_angles`:
two sine-cosine pairs instead of seven, equal to the printed ones to
rounding), which is what makes the compiled engine fast on this model.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace
from typing import Any

import numpy as np

from assc_verify._check import float_array
from assc_verify.dynamics import Array, Terms
from assc_verify.robots.scorbot import closed_form
from assc_verify.robots.scorbot.params import PaperParameters

_NAMES = tuple(PaperParameters.field_names())
_KAPPAS = tuple(_NAMES.index(f"kappa{i}") for i in range(1, 8))


@functools.lru_cache(maxsize=1)
def _symbolic() -> closed_form.SymbolicPaperModel:
    return closed_form.SymbolicPaperModel(closed_form.identity_angles)


class PaperDynamics:
    """Eq. (18) for the Scorbot-ER, in the paper's angles phi (3 coordinates)."""

    name = "eq18"
    n = 3
    parameter_names = _NAMES
    structure: tuple[str, ...] = ("eq18", "identity angles")

    def __init__(self, params: PaperParameters | None = None) -> None:
        self.params = params or PaperParameters()
        self.nominal = self.params.as_vector()
        self.nominal.setflags(write=False)  # shared: the nominal namespace below is built from it once
        self._nominal_ns = self._namespace(self.nominal)

    def _namespace(self, theta: Any) -> SimpleNamespace:
        return SimpleNamespace(**{n: theta[i] for i, n in enumerate(_NAMES)})

    def numpy_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        # the reference engine calls this at every stage of every step with the nominal vector itself: its
        # namespace is built once
        nominal = theta is None or theta is self.nominal
        ns = self._nominal_ns if nominal else self._namespace(float_array("theta", theta))
        x, dx = float_array("x", x), float_array("dx", dx)
        e = closed_form.eq18_entries(x, dx, ns, np.cos, np.sin, np.sign)
        return Terms(np.array(e["M"], dtype=float), np.array(e["C"], dtype=float), np.array(e["G"]), np.array(e["F"]))

    def batch_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        th = self.nominal if theta is None else float_array("theta", theta)
        return Terms(*closed_form.terms(x, dx, self._namespace(th)))

    def casadi_terms(self, x: Any, dx: Any, theta: Any) -> Terms:
        s = _symbolic()
        return Terms(*(s.function(k)(x, dx, theta) for k in ("M", "C", "G", "F")))

    def loaded(self, theta: Array, factor: float) -> Array:
        """kappa1..kappa7 (every moving link's mass and inertia) times ``factor``; the other entries unchanged."""
        out = np.array(theta, dtype=float)
        out[list(_KAPPAS)] *= factor
        return out
