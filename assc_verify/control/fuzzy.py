"""The fuzzy switching gain beta(||s||) of Sec. 2.3 (Figs. 1-3, Table 1).

One input, one output, seven rules AI -> AO, ..., GI -> GO, max-min
(Mamdani) inference and centroid defuzzification, with a pre-gain K1 on the
input and a post-gain K2 on the output:

    beta = K2 * centroid( max_k min(mu_k(u), nu_k(y)) ),   u = clip(K1 ||s||, 0, 1).

The paper shows the membership functions only as figures; the default
(``assumed``, docs/assumptions.md) is seven uniform triangles on [0, 1] with peaks
at k/6 and half-width 1/6, the same on the output.  Shapes are parameters.

Written by hand (a few lines of NumPy) rather than with a fuzzy-logic
package because the fast engine needs the same function inside compiled
CasADi code: :meth:`FuzzyGain.casadi_table` tabulates the exact Mamdani
output on a fine grid of u for a linear CasADi interpolant.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify.errors import ParameterError

Array = NDArray[np.float64]
_DEFAULT_PEAKS = tuple(k / 6.0 for k in range(7))
_DEFAULT_WIDTHS = tuple(1.0 / 6.0 for _ in range(7))


@dataclass(frozen=True)
class FuzzyGain:
    """Triangular membership functions on [0, 1]: peaks and half-widths, 7 rules.

    Attributes:
        input_peaks, input_half_widths: AI..GI (``assumed`` uniform).
        output_peaks, output_half_widths: AO..GO (``assumed`` uniform).
        resolution: points of the output universe for the centroid.
        table_points: points of u in the CasADi lookup table.
    """

    input_peaks: tuple[float, ...] = _DEFAULT_PEAKS
    input_half_widths: tuple[float, ...] = _DEFAULT_WIDTHS
    output_peaks: tuple[float, ...] = _DEFAULT_PEAKS
    output_half_widths: tuple[float, ...] = _DEFAULT_WIDTHS
    resolution: int = 1001
    table_points: int = 2001
    _cache: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("input_peaks", "input_half_widths", "output_peaks", "output_half_widths"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (7,) or not np.all(np.isfinite(v)):
                raise ParameterError(name, getattr(self, name), "must be 7 finite numbers (Table 1 has 7 rules)")
            if "width" in name and np.any(v <= 0):
                raise ParameterError(name, getattr(self, name), "half-widths must be > 0")
        if np.any(np.diff(self.input_peaks) <= 0) or np.any(np.diff(self.output_peaks) <= 0):
            raise ParameterError("peaks", (self.input_peaks, self.output_peaks), "must increase from A to G")

    @staticmethod
    def _tri(x: Array, peaks: Array, widths: Array) -> Array:
        return np.maximum(0.0, 1.0 - np.abs(x[..., None] - peaks) / widths)

    def centroid(self, u: ArrayLike) -> Array:
        """Defuzzified output in [0, 1] for inputs u (clipped to [0, 1]), exact Mamdani on the output grid."""
        uu = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        flat = np.atleast_1d(uu).ravel()
        fire = self._tri(flat, np.asarray(self.input_peaks), np.asarray(self.input_half_widths))
        y = np.linspace(0.0, 1.0, self.resolution)
        nu = self._tri(y, np.asarray(self.output_peaks), np.asarray(self.output_half_widths))  # (Y, 7)
        out = np.empty(flat.size)
        for a in range(0, flat.size, 256):  # chunks keep the (chunk, Y, 7) array small
            agg = np.max(np.minimum(fire[a : a + 256, None, :], nu[None, :, :]), axis=2)  # (chunk, Y)
            den = agg.sum(axis=1)
            out[a : a + 256] = np.where(den > 0, (agg * y).sum(axis=1) / np.where(den > 0, den, 1.0), 0.0)
        return out.reshape(np.shape(uu))

    def beta(self, s_norm: ArrayLike, K1: float = 1.0, K2: float = 0.5) -> Any:
        """beta = K2 * centroid(clip(K1 ||s||, 0, 1)) [N m]; scalar in, scalar out."""
        out = K2 * self.centroid(K1 * np.asarray(s_norm, dtype=float))
        return float(out) if np.ndim(out) == 0 else out

    def beta_range(self, K2: float = 0.5) -> tuple[float, float]:
        """Smallest and largest beta the system can deliver [N m] (over u in [0, 1])."""
        c = self.centroid(np.linspace(0.0, 1.0, self.table_points))
        return float(K2 * c.min()), float(K2 * c.max())

    def numpy_table(self) -> tuple[Array, Array]:
        """Knots u and centroid(u) of the lookup table, (table_points,) each."""
        if "np_table" not in self._cache:
            u = np.linspace(0.0, 1.0, self.table_points)
            self._cache["np_table"] = (u, self.centroid(u))
        return self._cache["np_table"]

    def casadi_table(self) -> ca.Function:
        """Linear interpolant of centroid(u) on u in [0, 1] (``table_points`` knots).

        The knots are equally spaced, so the interval of u is found by arithmetic (CasADi's ``exact``
        lookup: the integer part of u (n - 1)) instead of a binary search of the 2,001 knots, which took
        a tenth of a compiled closed loop's time.  Both find the same interval, and so the same value,
        except for u within a rounding error of a knot, where the two neighbouring pieces meet and agree
        to rounding (tests/test_control.py).
        """
        if "table" not in self._cache:
            u, c = self.numpy_table()
            opts = {"lookup_mode": ["exact"]}
            self._cache["table"] = ca.interpolant("fuzzy_centroid", "linear", [u], c, opts)
        return self._cache["table"]
