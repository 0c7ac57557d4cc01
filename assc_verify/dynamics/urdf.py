"""The rigid-body model of a URDF behind the :class:`~assc_verify.dynamics.DynamicsModel` interface.

Coordinates: the URDF's joint angles q (after locking, see
:class:`assc_verify.robot.Robot`).  Parameters: the 10 inertial parameters
of each moving body (:data:`assc_verify.dynamics.rigid_body.PARAMETER_NAMES`,
about the joint frame), so a load change or an identification error is a
change of this vector.  Friction: the URDF's ``<dynamics damping friction>``
as viscous plus Coulomb torques on q (not parametrised).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from assc_verify._check import float_array
from assc_verify.dynamics import Array, Terms
from assc_verify.dynamics.rigid_body import PARAMETER_NAMES, CasadiRigidBody


class UrdfDynamics:
    """M, C, G, F of a serial revolute chain, CasADi recursion over Pinocchio's model."""

    def __init__(self, model: pin.Model, source: str = "<model>") -> None:
        self._built_from = (model, source)
        self.body = CasadiRigidBody(model, source)
        self.n = self.body.n
        self.name = f"rigid body ({source})"
        names = [model.names[i] for i in range(1, model.njoints)]
        self.parameter_names = tuple(f"{j}.{p}" for j in names for p in PARAMETER_NAMES)
        self.nominal = self.body.nominal.copy()
        self.damping = np.array(model.damping, dtype=float)
        self.friction = np.array(model.friction, dtype=float)
        self.structure = (
            "rigid body",
            source,
            tuple(names),
            b"".join(np.asarray(a, dtype=float).tobytes() for a in self.body.axes),
            b"".join(model.jointPlacements[i].homogeneous.tobytes() for i in range(1, model.njoints)),
            tuple(model.gravity.linear),
            self.damping.tobytes(),
            self.friction.tobytes(),
        )
        b = self.body
        F = self._friction(b.dq)
        self._terms = ca.Function("terms", [b.q, b.dq, b.theta], [b.M, b.C, b.G, F], ["q", "dq", "theta"], list("MCGF"))

    def _friction(self, dx: Any) -> Any:
        """The URDF's viscous and Coulomb joint friction, F = d dx + f sign(dx)."""
        return ca.DM(self.damping) * dx + ca.DM(self.friction) * ca.sign(dx)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled as the Pinocchio model it is built from (its CasADi expressions are built again on loading), so
        that a robot with this model travels to a worker process."""
        return (UrdfDynamics, self._built_from)

    def numpy_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        th = self.nominal if theta is None else float_array("theta", theta)
        M, C, G, F = self._terms(float_array("x", x), float_array("dx", dx), th)
        return Terms(np.array(M), np.array(C), np.array(G).ravel(), np.array(F).ravel())

    def batch_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        """The CasADi recursion mapped over the N states (the same function as :meth:`numpy_terms`)."""
        th = self.nominal if theta is None else float_array("theta", theta)
        x, dx = np.atleast_2d(float_array("x", x)), np.atleast_2d(float_array("dx", dx))
        N, n = x.shape
        M, C, G, F = self._terms.map(N)(x.T, dx.T, th)
        M, C = (np.asarray(a).reshape(n, N, n).transpose(1, 0, 2) for a in (M, C))  # [M_1 ... M_N] side by side
        return Terms(M, C, np.asarray(G).T, np.asarray(F).T)

    def casadi_terms(self, x: Any, dx: Any, theta: Any) -> Terms:
        return Terms(*self._terms(x, dx, theta))

    def casadi_enclosure_terms(self, x: Any, dx: Any, theta: Any) -> Terms:
        """(M, C, G, F) as CasADi expressions written for interval enclosures: the same functions as
        :meth:`casadi_terms`'s (:attr:`~assc_verify.dynamics.rigid_body.CasadiRigidBody.enclosure_terms`)."""
        M, C, G = self.body.enclosure_terms(x, dx, theta)
        return Terms(M, C, G, self._friction(dx))

    def loaded(self, theta: Array, factor: float) -> Array:
        """Every body's 10 parameters times ``factor`` (mass and inertia scale together)."""
        return np.asarray(theta, dtype=float) * factor
