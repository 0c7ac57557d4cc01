"""Any robot's dynamics model as the closed-form side of the cross-check.

:class:`DynamicsClosedForm` takes a robot's :class:`~assc_verify.dynamics.DynamicsModel` (the URDF's rigid-body
recursion in CasADi, a plug-in's closed form, eq. (18) itself) at its nominal parameters and gives
:func:`~assc_verify.model.crosscheck.crosscheck` what it checks every closed form with: the terms in the model's
coordinates phi, and their exact derivatives by CasADi's automatic differentiation of the model's own CasADi
expressions (dM/dt along dphi, dM/dphi for the Christoffel matrix, dG/dphi for the potential test).  Property 1's
constants are the extremes over the cross-check's samples (they bound the true ones from inside), and the joint
box is the robot's (:meth:`~assc_verify.robot.Robot.joint_box`, one turn for a joint without limits) with its
rate limits.  So every model claim that applies to any robot is asked of the robot in hand with the same checks
as the paper's eq. (18).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import UserModelError
from assc_verify.model.checkers import christoffel_from_jacobian
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.model.property1 import Property1Result, sampled_property1

if TYPE_CHECKING:
    from assc_verify.robot import Robot

Array = NDArray[np.float64]


class DynamicsClosedForm:
    """A robot's dynamics model as a :class:`~assc_verify.model.crosscheck.ClosedForm`, with exact derivatives.

    Args:
        robot: the robot (its dynamics model at its nominal parameters, its angle map, joint box and rate limits).
    """

    exact_derivatives = True

    def __init__(self, robot: Robot) -> None:
        from assc_verify.robot import require_robot

        robot = require_robot(robot)
        model, n = robot.dynamics, robot.n
        self.name = model.name if robot.name in model.name else f"{model.name} of {robot.name}"
        self.n = n
        self.angle_map = robot.angle_map
        lo, hi = robot.joint_box()
        self.limits: tuple[Any, Any, Any] = (lo, hi, np.asarray(robot.velocity_limit, dtype=float))
        self.derivatives = "exact (CasADi automatic differentiation of the robot's dynamics model)"
        x, dx = ca.SX.sym("phi", n), ca.SX.sym("dphi", n)
        M, C, G, F = model.casadi_terms(x, dx, ca.DM(np.asarray(model.nominal, dtype=float)))
        vecM = ca.reshape(M, n * n, 1)
        dM = ca.jacobian(vecM, x)  # (n n, n): column k is vec(dM/dphi_k), column-major vec
        self._terms = ca.Function("terms", [x, dx], [M, C, G, F])
        self._dM = ca.Function("dM", [x], [dM])
        self._Mdot = ca.Function("Mdot", [x, dx], [ca.reshape(ca.mtimes(dM, dx), n, n)])
        self._dG = ca.Function("dG", [x], [ca.jacobian(G, x)])

    def require(self, urdf: RigidBodyModel) -> None:
        if self.n != urdf.nv:
            raise UserModelError(self.name, f"has {self.n} coordinates; the URDF {urdf.source} has {urdf.nv} joints")

    def _batch(self, f: ca.Function, *args: Array) -> list[Array]:
        """``f`` over the N rows of its arguments, each output stacked to (N, ...)."""
        N = args[0].shape[0]
        out = f.map(N)(*[np.asarray(a, dtype=float).T for a in args])
        outs = out if isinstance(out, (list, tuple)) else [out]
        result = []
        for k, o in enumerate(outs):
            rows, cols = f.size1_out(k), f.size2_out(k)
            a = np.asarray(o, dtype=float)  # (rows, cols N): the N results side by side
            result.append(a.reshape(rows, N, cols).transpose(1, 0, 2) if cols > 1 else a.T.reshape(N, rows))
        return result

    def terms(self, phi: Array, dphi: Array) -> tuple[Array, Array, Array, Array]:
        M, C, G, F = self._batch(self._terms, phi, dphi)
        return M, C, G, F

    def mass_matrix(self, phi: Array) -> Array:
        return self.terms(phi, np.zeros_like(phi))[0]

    def gravity(self, phi: Array) -> Array:
        return self.terms(phi, np.zeros_like(phi))[2]

    def mass_matrix_dot(self, phi: Array, dphi: Array) -> Array:
        return self._batch(self._Mdot, phi, dphi)[0]

    def _partials(self, phi: Array) -> Array:
        """D[N, i, j, k] = dM_ij/dphi_k (the Christoffel matrix's input)."""
        n = self.n
        dM = self._batch(self._dM, phi)[0]  # (N, n n, n), rows column-major vec(M)
        return dM.reshape(-1, n, n, n).transpose(0, 2, 1, 3)

    def christoffel(self, phi: Array, dphi: Array) -> Array:
        return christoffel_from_jacobian(self._partials(phi), dphi)

    def gravity_jacobian(self, phi: Array) -> Array:
        return self._batch(self._dG, phi)[0]

    def property1(
        self, phi: Array, dphi: Array, M: Array, C: Array, G: Array, box: tuple[Array, Array, Array]
    ) -> tuple[Property1Result, str]:
        C2 = self.terms(phi, 2.0 * dphi)[1]
        return sampled_property1(M, C, G, dphi, C2, box[2], phi), f"extremes over the {phi.shape[0]} samples (grid 0)"


__all__ = ["DynamicsClosedForm"]
