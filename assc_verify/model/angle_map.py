"""Constant linear maps phi = T q between a dynamics model's coordinates and a URDF's joint angles.

Rates map the same way (dphi = T dq, ddphi = T ddq).  Torques, inertia and
Coriolis matrices follow from virtual work, tau_q^T dq = tau_phi^T dphi:

    tau_q = T^T tau_phi,   M_q = T^T M_phi T,   C_q = T^T C_phi T,   G_q = T^T G_phi,

and, since T is constant, dM_q/dt = T^T dM_phi/dt T and the Christoffel
symbols transform as a tensor (the Christoffel C of M_q is T^T C_phi T).
The paper's robot's map (its absolute angles) lives with that robot, in its
plug-in package (:mod:`assc_verify.robots.scorbot.angles`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import finite_array, float_array
from assc_verify.errors import ArgumentTypeError, ComplexArrayError, ParameterError, ShapeError

Array = NDArray[np.float64]


def _vectors(name: str, x: ArrayLike, n: int) -> Array:
    """(n,) or (N, n) finite numbers, or a typed error naming the argument."""
    a = finite_array(name, x, last=n)
    if a.ndim > 2:
        raise ShapeError(name, a.shape, f"({n},) or (N, {n})")
    return a


def _matrices(name: str, x: ArrayLike, n: int) -> Array:
    """(n, n) or (N, n, n) finite numbers."""
    a = finite_array(name, x, last=n)
    if a.ndim not in (2, 3) or a.shape[-2] != n:
        raise ShapeError(name, a.shape, f"({n}, {n}) or (N, {n}, {n})")
    return a


@dataclass(frozen=True)
class AngleMap:
    """A constant linear map phi = T q between two sets of n joint coordinates.

    :meth:`identity` gives the map of a model written in the URDF's own joint angles.  Vectors may be (n,)
    or (N, n); matrices (n, n) or (N, n, n).
    """

    T: Array

    def __post_init__(self) -> None:
        try:
            T = float_array("T", self.T)
        except ComplexArrayError:
            raise ParameterError("T", self.T, "must be a real matrix (complex entries are refused)") from None
        except ArgumentTypeError:
            raise ParameterError("T", self.T, "must be a finite square matrix") from None
        if T.ndim != 2 or T.shape[0] != T.shape[1] or T.shape[0] < 1 or not np.all(np.isfinite(T)):
            raise ParameterError("T", self.T, "must be a finite square matrix")
        # invertibility relative to the matrix's own scale: 1e-5 I is as invertible as I
        if np.linalg.cond(T) > 1e12:
            raise ParameterError("T", self.T, f"must be invertible (its condition number is {np.linalg.cond(T):.3g})")
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "_Tinv", np.linalg.inv(T))

    @classmethod
    def identity(cls, n: int) -> AngleMap:
        """phi = q for n coordinates."""
        return cls(np.eye(n))

    @property
    def is_identity(self) -> bool:
        """phi = q exactly."""
        return bool(np.array_equal(self.T, np.eye(self.n)))

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return int(self.T.shape[0])

    @property
    def T_inv(self) -> Array:
        """T^-1, so that q = T^-1 phi."""
        return self._Tinv  # type: ignore[attr-defined,no-any-return]

    # joint coordinates and their rates (the same linear map)
    def phi_from_q(self, q: ArrayLike) -> Array:
        """Paper angles (or rates) from URDF joint angles (or rates)."""
        return _vectors("q", q, self.n) @ self.T.T

    def q_from_phi(self, phi: ArrayLike) -> Array:
        """URDF joint angles (or rates) from paper angles (or rates)."""
        return _vectors("phi", phi, self.n) @ self.T_inv.T

    def phi_box(self, q_lower: ArrayLike, q_upper: ArrayLike) -> tuple[Array, Array]:
        """The smallest box of paper angles that holds phi = T q for every q in the box [q_lower, q_upper]."""
        lo, hi = _vectors("q_lower", q_lower, self.n), _vectors("q_upper", q_upper, self.n)
        for name, v in (("q_lower", lo), ("q_upper", hi)):
            if v.shape != (self.n,):
                raise ShapeError(name, v.shape, f"({self.n},)")
        return np.minimum(self.T * lo, self.T * hi).sum(axis=1), np.maximum(self.T * lo, self.T * hi).sum(axis=1)

    # generalised forces
    def tau_q_from_phi(self, tau_phi: ArrayLike) -> Array:
        """tau_q = T^T tau_phi [N m]."""
        return _vectors("tau_phi", tau_phi, self.n) @ self.T

    def tau_phi_from_q(self, tau_q: ArrayLike) -> Array:
        """tau_phi = T^-T tau_q [N m]."""
        return _vectors("tau_q", tau_q, self.n) @ self.T_inv

    # matrices that act on rates and return forces (M, C, dM/dt, ...)
    def matrix_q_from_phi(self, A_phi: ArrayLike) -> Array:
        """A_q = T^T A_phi T for inertia-like matrices."""
        return self.T.T @ _matrices("A_phi", A_phi, self.n) @ self.T

    def matrix_phi_from_q(self, A_q: ArrayLike) -> Array:
        """A_phi = T^-T A_q T^-1."""
        return self.T_inv.T @ _matrices("A_q", A_q, self.n) @ self.T_inv
