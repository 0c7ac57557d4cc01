"""The paper's closed-form Scorbot-ER dynamics, eq. (18), in absolute angles phi.

    M(phi) ddphi + C(phi, dphi) dphi + G(phi) + F(dphi) = tau - tau_d     (1)

phi2 is the upper arm's elevation above the horizontal and phi3 the
forearm's (absolute angles, see docs/assumptions.md).  The formulas are written
once, in :func:`eq18_entries`, over an abstract ``cos``/``sin``/``sign``;
two evaluators use them:

* NumPy functions :func:`mass_matrix`, :func:`coriolis_matrix`,
  :func:`gravity`, :func:`friction` (vectorised over a leading sample axis);
* :class:`SymbolicPaperModel`, the same expressions in CasADi, from which
  exact derivatives (dM/dt, the Christoffel-symbol Coriolis matrix of M, the
  Jacobian of G) are obtained by automatic differentiation.

Units: phi [rad], dphi [rad/s], M [kg m^2], C [kg m^2/s], G, F, tau [N m].
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property
from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import as_samples
from assc_verify.compiled import SampleMap
from assc_verify.errors import ShapeError
from assc_verify.robots.scorbot.params import PaperParameters

Array = NDArray[np.float64]


Angles = Callable[[Any, Any, Callable[[Any], Any], Callable[[Any], Any]], tuple[Callable[[], Any], ...]]


def printed_angles(
    p2: Any, p3: Any, cos: Callable[[Any], Any], sin: Callable[[Any], Any]
) -> tuple[Callable[[], Any], ...]:
    """The cosines and sines eq. (18) uses, as printed: (cos, sin) of phi2, phi3, 2 phi2, 2 phi3 and
    phi3 - phi2, each computed where the formula uses it (so a symbolic model has the printed graph)."""
    return (
        *(lambda: cos(p2), lambda: sin(p2), lambda: cos(p3), lambda: sin(p3)),
        *(lambda: cos(2.0 * p2), lambda: sin(2.0 * p2), lambda: cos(2.0 * p3), lambda: sin(2.0 * p3)),
        *(lambda: cos(p3 - p2), lambda: sin(p3 - p2)),
    )


def identity_angles(
    p2: Any, p3: Any, cos: Callable[[Any], Any], sin: Callable[[Any], Any]
) -> tuple[Callable[[], Any], ...]:
    """The same ten numbers from the cosines and sines of phi2 and phi3 alone, by the double-angle and
    difference formulas: two sine-cosine pairs instead of five, equal to the printed ones to rounding
    (tests/test_closed_form.py).  The fast engine's plant uses them: the pairs were a sixth of its time."""
    c2, s2, c3, s3 = cos(p2), sin(p2), cos(p3), sin(p3)
    values = (
        *(c2, s2, c3, s3),
        *(c2 * c2 - s2 * s2, 2.0 * (s2 * c2), c3 * c3 - s3 * s3, 2.0 * (s3 * c3), c3 * c2 + s3 * s2, s3 * c2 - c3 * s2),
    )
    return tuple((lambda v=v: v) for v in values)


def angle_values(angles: Angles, p2: Any, p3: Any, cos: Callable[[Any], Any], sin: Callable[[Any], Any]) -> tuple:
    """The ten numbers of :func:`printed_angles` or :func:`identity_angles` (for tests and notebooks)."""
    return tuple(f() for f in angles(p2, p3, cos, sin))


def eq18_entries(
    phi: Any,
    dphi: Any,
    P: Any,
    cos: Callable[[Any], Any],
    sin: Callable[[Any], Any],
    sign: Callable[[Any], Any],
    angles: Angles = printed_angles,
) -> dict[str, list[list[Any]] | list[Any]]:
    """Entries of M, C, G and F exactly as printed in eq. (18).

    Args:
        phi: (phi1, phi2, phi3), scalars or equally shaped arrays [rad].
        dphi: (dphi1, dphi2, dphi3) [rad/s].
        P: anything with the attributes of :class:`PaperParameters`.
        cos, sin, sign: the backend's functions.
        angles: how the cosines and sines are computed (:func:`printed_angles`, or
            :func:`identity_angles`): ten functions of no argument, called where the formula uses them.

    Returns:
        ``{"M": 3x3 nested list, "C": 3x3, "G": 3, "F": 3}``.
    """
    _, p2, p3 = phi
    d1, d2, d3 = dphi
    c2, s2, c3, s3, c22, s22, c33, s33, c32, s32 = angles(p2, p3, cos, sin)
    le, l2, g = P.ae, P.a2, P.g
    k: list[Any] = [None] + [getattr(P, f"kappa{i}") for i in range(1, 14)]  # k[i] is kappa_i
    zero = 0.0 * p2
    m111 = 2.0 * k[1] * le * c2()
    m112 = 2.0 * k[2] * (le + l2 * c2()) * c3()
    m113 = 0.5 * k[3] * c22()
    m114 = 0.5 * k[4] * c33() + k[5]
    m11 = m111 + m112 + m113 + m114
    m23 = l2 * k[2] * c32()
    M = [
        [m11, zero, zero],
        [zero, k[6] + zero, m23],
        [zero, m23, k[7] + zero],
    ]
    chi1 = -(k[1] * le * s2() + k[2] * l2 * s2() * c3() + 0.5 * k[3] * s22())
    chi2 = -(k[2] * (le + l2 * c2()) * s3() + 0.5 * k[4] * s33())
    chi3 = l2 * k[2] * s32()
    C = [
        [chi1 * d2 + chi2 * d3, chi1 * d1, chi2 * d1],
        [-chi1 * d1, zero, -chi3 * d3],
        [-chi2 * d1, chi3 * d2, zero],
    ]
    G = [zero, k[1] * g * c2(), k[2] * g * c3()]
    F = [
        k[8] * d1 + k[11] * sign(d1),
        k[9] * d2 + k[12] * sign(d2),
        k[10] * d3 + k[13] * sign(d3),
    ]
    return {"M": M, "C": C, "G": G, "F": F}


def _numpy_entries(phi: ArrayLike, dphi: ArrayLike | None, params: PaperParameters) -> tuple[dict[str, Any], bool]:
    ph, single = as_samples(phi, "phi")
    if dphi is None:
        dph = np.zeros_like(ph)
    else:
        dph, _ = as_samples(dphi, "dphi")
        if dph.shape != ph.shape:
            raise ShapeError("dphi", np.shape(dphi), f"the shape of phi, {np.shape(phi)}")
    entries = eq18_entries(ph.T, dph.T, params, np.cos, np.sin, np.sign)
    return entries, single


def _matrix(rows: list[list[Any]], single: bool) -> Array:
    out = np.moveaxis(np.array(rows, dtype=float), -1, 0)
    return out[0] if single else out


def _vector(items: list[Any], single: bool) -> Array:
    out = np.array(items, dtype=float).T
    return out[0] if single else out


def mass_matrix(phi: ArrayLike, params: PaperParameters | None = None) -> Array:
    """Inertia matrix M(phi) of eq. (18).

    Args:
        phi: absolute joint angles, shape (3,) or (N, 3) [rad].
        params: model parameters (default: the paper's).

    Returns:
        M, shape (3, 3) or (N, 3, 3) [kg m^2].
    """
    entries, single = _numpy_entries(phi, None, params or PaperParameters())
    return _matrix(entries["M"], single)


def coriolis_matrix(phi: ArrayLike, dphi: ArrayLike, params: PaperParameters | None = None) -> Array:
    """Coriolis-centripetal matrix C(phi, dphi) of eq. (18).

    Args:
        phi: shape (3,) or (N, 3) [rad].
        dphi: same shape as phi [rad/s].
        params: model parameters (default: the paper's).

    Returns:
        C, shape (3, 3) or (N, 3, 3) [kg m^2/s].
    """
    entries, single = _numpy_entries(phi, dphi, params or PaperParameters())
    return _matrix(entries["C"], single)


def gravity(phi: ArrayLike, params: PaperParameters | None = None) -> Array:
    """Gravity vector G(phi) of eq. (18), shape (3,) or (N, 3) [N m]."""
    entries, single = _numpy_entries(phi, None, params or PaperParameters())
    return _vector(entries["G"], single)


def terms(phi: ArrayLike, dphi: ArrayLike, params: Any = None) -> tuple[Array, Array, Array, Array]:
    """M, C, G and F of eq. (18) at once (one evaluation of the formulas; each equal to its own function's).

    Args:
        phi, dphi: shape (3,) or (N, 3) [rad, rad/s].
        params: the table (or anything with its attributes; default the paper's).
    """
    entries, single = _numpy_entries(phi, dphi, params or PaperParameters())
    return (
        _matrix(entries["M"], single),
        _matrix(entries["C"], single),
        _vector(entries["G"], single),
        _vector(entries["F"], single),
    )


def friction(dphi: ArrayLike, params: PaperParameters | None = None) -> Array:
    """Friction F(dphi) of eq. (18): viscous plus Coulomb, on the absolute rates.

    Args:
        dphi: shape (3,) or (N, 3) [rad/s].

    Returns:
        F, shape (3,) or (N, 3) [N m].  sgn(0) = 0.
    """
    dph, single = as_samples(dphi, "dphi")
    entries, _ = _numpy_entries(np.zeros_like(dph), dph, params or PaperParameters())
    return _vector(entries["F"], single)


class SymbolicPaperModel:
    """Eq. (18) in CasADi, with the parameters as a symbolic input.

    All functions take ``p``, the (18,) vector :meth:`PaperParameters.as_vector`,
    so one compiled graph serves every parameter table.  The Functions accept
    column inputs of one sample; use ``.map(N)`` (see :meth:`batch`) for N
    samples at once.
    """

    def __init__(self, angles: Angles = printed_angles) -> None:
        self.phi = ca.SX.sym("phi", 3)
        self.dphi = ca.SX.sym("dphi", 3)
        self.p = ca.SX.sym("p", len(PaperParameters.field_names()))
        P = SimpleNamespace(**{n: self.p[i] for i, n in enumerate(PaperParameters.field_names())})
        e = eq18_entries(
            [self.phi[i] for i in range(3)],
            [self.dphi[i] for i in range(3)],
            P,
            ca.cos,
            ca.sin,
            ca.sign,
            angles,
        )
        self.M = ca.vertcat(*[ca.horzcat(*row) for row in e["M"]])
        self.C = ca.vertcat(*[ca.horzcat(*row) for row in e["C"]])
        self.G = ca.vertcat(*e["G"])
        self.F = ca.vertcat(*e["F"])

    @cached_property
    def dMdt(self) -> ca.SX:
        """dM/dt = sum_k dM/dphi_k dphi_k, by automatic differentiation."""
        cols = [ca.jtimes(self.M[:, j], self.phi, self.dphi) for j in range(3)]
        return ca.horzcat(*cols)

    @cached_property
    def christoffel_C(self) -> ca.SX:
        """The Christoffel-symbol Coriolis matrix of M.

        C_kj = sum_i c_ijk dphi_i with
        c_ijk = 1/2 (dM_kj/dphi_i + dM_ki/dphi_j - dM_ij/dphi_k).
        """
        dM = [ca.jacobian(self.M[:, j], self.phi) for j in range(3)]  # dM[j][k, i] = dM_kj/dphi_i
        rows = []
        for kk in range(3):
            row = []
            for j in range(3):
                acc: Any = 0  # then an SX
                for i in range(3):
                    c = 0.5 * (dM[j][kk, i] + dM[i][kk, j] - dM[j][i, kk])
                    acc = acc + c * self.dphi[i]
                row.append(acc)
            rows.append(ca.horzcat(*row))
        return ca.vertcat(*rows)

    @cached_property
    def alternative_C(self) -> ca.SX:
        """A Coriolis factorisation that is *not* the Christoffel one.

        C_alt = dM/dt - 1/2 (d(M dphi)/dphi)^T gives the same vector C_alt dphi
        as the Christoffel matrix, but dM/dt - 2 C_alt is in general not skew.
        It exists to show that Property 2 depends on which C is chosen, and
        to test that the skew-symmetry checker objects.
        """
        J = ca.jacobian(ca.mtimes(self.M, self.dphi), self.phi)
        return self.dMdt - 0.5 * J.T

    @cached_property
    def dGdphi(self) -> ca.SX:
        """Jacobian dG/dphi (symmetric if and only if G has a potential locally)."""
        return ca.jacobian(self.G, self.phi)

    def function(self, name: str) -> ca.Function:
        """A CasADi Function of (phi, dphi, p) for one of the expressions.

        Args:
            name: ``"M"``, ``"C"``, ``"G"``, ``"F"``, ``"dMdt"``,
                ``"christoffel_C"``, ``"alternative_C"`` or ``"dGdphi"``.
        """
        expr = getattr(self, name)
        return ca.Function(name, [self.phi, self.dphi, self.p], [expr], ["phi", "dphi", "p"], [name])

    def batch(self, name: str, phi: ArrayLike, dphi: ArrayLike | None, params: PaperParameters) -> Array:
        """Evaluate an expression at N samples.

        Args:
            name: see :meth:`function`.
            phi: (N, 3) [rad].
            dphi: (N, 3) [rad/s] or None for zeros.
            params: model parameters.

        Returns:
            (N, 3, 3) for matrices, (N, 3) for vectors.
        """
        ph, _ = as_samples(phi, "phi")
        dph = np.zeros_like(ph) if dphi is None else as_samples(dphi, "dphi")[0]
        n = ph.shape[0]
        (out,) = self._mapped(name, n)(ph, dph, params.as_vector())
        return out

    def _mapped(self, name: str, n: int) -> SampleMap:
        key = (name, n)
        cache = self.__dict__.setdefault("_map_cache", {})
        if key not in cache:
            cache[key] = SampleMap(self.function(name), n)
        return cache[key]
