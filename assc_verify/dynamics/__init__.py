"""Dynamics models: one interface, several robots and closed forms.

A dynamics model gives the terms of M(x) ddx + C(x, dx) dx + G(x) + F(dx) = tau
in its own coordinates x, as functions of the state and a parameter vector,
for two backends: NumPy (one state, float arrays) and CasADi (SX
expressions, which the compiled engine and the exact Lyapunov derivative
use).  Implementations:

* :class:`assc_verify.robots.scorbot.dynamics.PaperDynamics` - the paper's eq. (18)
  for the Scorbot-ER, in its absolute angles phi;
* :class:`assc_verify.dynamics.urdf.UrdfDynamics` - the rigid-body model of
  any serial revolute URDF (Pinocchio's reading), in its joint angles q;
* :class:`assc_verify.dynamics.user.UserModel` - a user's closed form in
  NumPy, loaded from a Python file (NumPy backend only).
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Terms(NamedTuple):
    """The four terms at one state: M (n, n) [kg m^2], C (n, n) [kg m^2/s], G (n,) [N m], F (n,) [N m]."""

    M: Any
    C: Any
    G: Any
    F: Any


@runtime_checkable
class DynamicsModel(Protocol):
    """What every dynamics model provides.

    Attributes:
        name: a short name for messages and reports.
        n: number of coordinates.
        parameter_names: names of the entries of the parameter vector.
        nominal: the nominal parameter vector.
        structure: what the CasADi terms are built from besides the state and theta (models with equal
            structures give the same expressions, so the compiled engine builds their loop once).
    """

    name: str
    n: int
    parameter_names: tuple[str, ...]
    nominal: Array
    structure: tuple[Any, ...]

    def numpy_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        """(M, C, G, F) at one state, as float arrays."""
        ...

    def batch_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        """(M, C, G, F) at N states x, dx (N, n): stacked, (N, n, n), (N, n, n), (N, n), (N, n)."""
        ...

    def casadi_terms(self, x: Any, dx: Any, theta: Any) -> Terms:
        """(M, C, G, F) as CasADi expressions of SX x, dx and theta."""
        ...

    def loaded(self, theta: Array, factor: float) -> Array:
        """The parameter vector after a load change: every moving link's mass and inertia times ``factor``."""
        ...


__all__ = ["DynamicsModel", "Terms"]
