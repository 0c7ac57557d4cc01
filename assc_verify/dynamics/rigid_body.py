"""Rigid-body dynamics of any serial revolute chain in CasADi, from a Pinocchio model.

M(q), C(q, dq), G(q) as CasADi expressions of q, dq and the links' inertial
parameters, so that the compiled engine, the exact Lyapunov derivative and the
cross-check work for any robot, not only eq. (18)'s Scorbot.

The recursion is the recursive Newton-Euler algorithm (Featherstone, *Rigid
Body Dynamics Algorithms*, 2008, Table 5.1) written over Pinocchio's model
data: each joint's placement in its parent (``jointPlacements``), its axis,
and each body's 10 inertial parameters in Pinocchio's order
``(m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)`` about the
joint frame (``Inertia.toDynamicParameters``).  From it:

* G(q) = RNEA(q, 0, 0) with gravity,
* column j of M(q) = RNEA(q, 0, e_j) without gravity,
* C(q, dq) = the Christoffel-symbol matrix of M, by CasADi's exact Jacobian
  (the C that Pinocchio's ``computeCoriolisMatrix`` returns; the tests
  compare the two), so that dM/dt - 2C is skew by construction.

Why not ``adam-robotics``, which builds the same expressions from a URDF:
adam 0.5.0 reads the URDF again with its own parser and can only freeze a
joint at zero, whereas a :class:`assc_verify.robot.Robot` locks joints at a
stated configuration with Pinocchio's ``buildReducedModel``; and it fails on
the Panda with the finger joints left out (a 6x6 by 12x1 product inside its
CRBA).  Working on Pinocchio's reduced model keeps one reading of the URDF for
every engine.  Where adam loads a robot (the UR5), the tests compare it too.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from assc_verify.errors import StructureError

Array = NDArray[np.float64]
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""The 10 inertial parameters of one body, Pinocchio's order, about the joint frame [kg, kg m, kg m^2]."""

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


def joint_axes(model: pin.Model, source: str = "<model>") -> list[Array]:
    """The unit rotation axis of each joint, in its own frame; the chain must be serial and revolute.

    Raises:
        StructureError: a joint that is not a 1-DoF revolute joint (a continuous joint reaches here as its
            revolute copy, :func:`assc_verify.model.pinocchio_model.revolute_copies`), or a branch.
    """
    axes = []
    for i in range(1, model.njoints):
        j = model.joints[i]
        kind = j.shortname()
        if kind in _AXES:
            axes.append(np.array(_AXES[kind]))
        elif kind == "JointModelRevoluteUnaligned":
            axes.append(np.array(j.extract().axis, dtype=float).ravel())
        else:
            raise StructureError(
                source, f"joint {model.names[i]} is {kind}; only 1-DoF revolute joints are supported (lock the others)"
            )
        if int(model.parents[i]) != i - 1:
            raise StructureError(
                source, f"joint {model.names[i]} hangs from joint {model.parents[i]}; not a serial chain"
            )
    return axes


def _rotation(axis: Array, angle: ca.SX) -> ca.SX:
    """Rodrigues' formula for a unit axis."""
    K = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return ca.DM.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * ca.mtimes(K, K)


def _congruence(axis: Array, angle: ca.SX, X: ca.SX) -> ca.SX:
    """R X R^T for R = _rotation(axis, angle), written in cos a, sin a, cos 2a and sin 2a.

    With R = I + s K + (1 - c) K^2 (s = sin a, c = cos a) and s^2 = (1 - cos 2a) / 2, s (1 - c) = s - sin 2a / 2,
    (1 - c)^2 = 3/2 - 2c + cos 2a / 2, R X R^T = (X + B - D/2 + 3F/2) + c (-B - 2F) + s (A + E) + cos 2a (D + F) / 2
    - sin 2a E / 2, with A = KX - XK, B = K^2 X + X K^2, D = KXK, E = KXK^2 - K^2XK, F = K^2 X K^2.  The same matrix
    as the product; but each entry now holds each trigonometric function of the angle once, where the product's
    holds c^2, s^2 and cs, whose interval enclosures do not know c^2 + s^2 = 1 (the certificates' enclosures of M,
    :mod:`assc_verify.certify.property1`)."""
    K = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    Q = ca.mtimes(K, K)
    A = ca.mtimes(K, X) - ca.mtimes(X, K)
    B = ca.mtimes(Q, X) + ca.mtimes(X, Q)
    D = ca.mtimes(ca.mtimes(K, X), K)
    E = ca.mtimes(ca.mtimes(K, X), Q) - ca.mtimes(ca.mtimes(Q, X), K)
    F = ca.mtimes(ca.mtimes(Q, X), Q)
    c, s, c2, s2 = ca.cos(angle), ca.sin(angle), ca.cos(2 * angle), ca.sin(2 * angle)
    return (X + B - D / 2 + 1.5 * F) + c * (-B - 2 * F) + s * (A + E) + c2 * (D + F) / 2 - s2 * E / 2


def _inertia(theta: Any, k: int) -> tuple[Any, Any, Any]:
    """Body k's mass, first moment (3,) and inertia about its frame's origin (3, 3) from theta."""
    th = theta[10 * k : 10 * k + 10]
    I = ca.vertcat(ca.horzcat(th[4], th[5], th[7]), ca.horzcat(th[5], th[6], th[8]), ca.horzcat(th[7], th[8], th[9]))
    return th[0], th[1:4], I


def christoffel(dM: list[Any], dq: Any) -> Any:
    """The Christoffel-symbol Coriolis matrix from dM[j][k, i] = dM_kj / dq_i:
    C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i, (n, n)."""
    n = len(dM)
    rows = []
    for k in range(n):
        row = []
        for j in range(n):
            acc: Any = 0  # then an SX
            for i in range(n):
                acc = acc + 0.5 * (dM[j][k, i] + dM[i][k, j] - dM[j][i, k]) * dq[i]
            row.append(acc)
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


class CasadiRigidBody:
    """RNEA, M, C and G of a serial revolute chain as CasADi SX expressions.

    Args:
        model: a Pinocchio model of 1-DoF revolute joints in series (a
            :class:`assc_verify.robot.Robot`'s reduced model).
        source: for messages.

    Attributes:
        n: number of joints.
        q, dq: the SX symbols of the expressions, (n,) each.
        theta: SX symbol of the inertial parameters, (10 n,), body by body.
        nominal: the model's own inertial parameters, (10 n,).
        gravity: the model's gravity (linear part) [m/s^2].
    """

    def __init__(self, model: pin.Model, source: str = "<model>") -> None:
        self.axes = joint_axes(model, source)
        self.n = len(self.axes)
        self._placements = [model.jointPlacements[i] for i in range(1, model.njoints)]
        self.nominal = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])
        self.gravity = np.array(model.gravity.linear, dtype=float)
        self.q = ca.SX.sym("q", self.n)
        self.dq = ca.SX.sym("dq", self.n)
        self.theta = ca.SX.sym("theta", 10 * self.n)

    def rnea(self, q: ca.SX, dq: ca.SX, ddq: ca.SX | ca.DM, theta: ca.SX, gravity: bool = True) -> ca.SX:
        """tau = M(q) ddq + C(q, dq) dq + G(q) (G only with ``gravity``), (n,) SX."""
        n = self.n
        w, v = ca.SX.zeros(3), ca.SX.zeros(3)
        dw = ca.SX.zeros(3)
        dv = ca.DM(-self.gravity) if gravity else ca.SX.zeros(3)
        frames, forces = [], []
        for i in range(n):
            pl = self._placements[i]
            R = ca.mtimes(ca.DM(pl.rotation), _rotation(self.axes[i], q[i]))  # child -> parent
            p = ca.DM(pl.translation)
            a = ca.DM(self.axes[i])
            Rt = R.T
            # velocity and acceleration of body i, in its own frame
            w_i = ca.mtimes(Rt, w) + a * dq[i]
            v_i = ca.mtimes(Rt, v - ca.cross(p, w))
            dw_i = ca.mtimes(Rt, dw) + a * ddq[i] + ca.cross(w_i, a * dq[i])
            dv_i = ca.mtimes(Rt, dv - ca.cross(p, dw)) + ca.cross(v_i, a * dq[i])
            m, h, I = _inertia(theta, i)
            # spatial inertia about the frame origin: l = m v + w x h, k = I w + h x v
            f_a = m * dv_i + ca.cross(dw_i, h)
            n_a = ca.mtimes(I, dw_i) + ca.cross(h, dv_i)
            l_v = m * v_i + ca.cross(w_i, h)
            k_v = ca.mtimes(I, w_i) + ca.cross(h, v_i)
            f = f_a + ca.cross(w_i, l_v)
            nn = n_a + ca.cross(w_i, k_v) + ca.cross(v_i, l_v)
            frames.append((R, p, a))
            forces.append([f, nn])
            w, v, dw, dv = w_i, v_i, dw_i, dv_i
        tau: list[Any] = [None] * n
        for i in reversed(range(n)):
            R, p, a = frames[i]
            f, nn = forces[i]
            tau[i] = ca.dot(a, nn)
            if i > 0:
                fp = ca.mtimes(R, f)
                forces[i - 1][0] = forces[i - 1][0] + fp
                forces[i - 1][1] = forces[i - 1][1] + ca.cross(p, fp) + ca.mtimes(R, nn)
        return ca.vertcat(*tau)

    def potential(self, q: ca.SX, theta: ca.SX) -> ca.SX:
        """The potential energy U(q, theta) [J] in the base frame, with G = dU/dq: -g . (m_i o_i + R_i h_i) summed
        over the bodies (o_i, R_i body i's frame by the forward kinematics, h_i its first moment, theta[10 i + 1 :
        10 i + 4]).  The same G as :meth:`rnea`'s, written without its backward pass: each angle enters one chain
        of rotations instead of a chain down and back up, which an interval enclosure of G needs
        (:mod:`assc_verify.certify.property1`)."""
        R: Any = ca.DM.eye(3)
        o: Any = ca.DM.zeros(3)
        g = ca.DM(self.gravity)
        U: Any = 0
        for i in range(self.n):
            pl = self._placements[i]
            o = o + ca.mtimes(R, ca.DM(pl.translation))
            R = ca.mtimes(ca.mtimes(R, ca.DM(pl.rotation)), _rotation(self.axes[i], q[i]))
            U = U - ca.dot(g, theta[10 * i] * o + ca.mtimes(R, theta[10 * i + 1 : 10 * i + 4]))
        return U

    @cached_property
    def M(self) -> ca.SX:
        """M(q, theta), (n, n): column j is RNEA(q, 0, e_j) without gravity (symmetrised)."""
        z = ca.SX.zeros(self.n)
        cols = [self.rnea(self.q, z, ca.DM(np.eye(self.n)[:, j]), self.theta, gravity=False) for j in range(self.n)]
        M = ca.horzcat(*cols)
        return 0.5 * (M + M.T)

    @cached_property
    def G(self) -> ca.SX:
        """G(q, theta), (n,)."""
        z = ca.SX.zeros(self.n)
        return self.rnea(self.q, z, z, self.theta, gravity=True)

    @cached_property
    def Cv(self) -> ca.SX:
        """C(q, dq) dq by RNEA without gravity, (n,)."""
        return self.rnea(self.q, self.dq, ca.SX.zeros(self.n), self.theta, gravity=False)

    @cached_property
    def dM(self) -> list[ca.SX]:
        """dM[j][k, i] = dM_kj / dq_i (exact)."""
        return [ca.jacobian(self.M[:, j], self.q) for j in range(self.n)]

    @cached_property
    def C(self) -> ca.SX:
        """The Christoffel-symbol Coriolis matrix of M, (n, n) (:func:`christoffel`)."""
        return christoffel(self.dM, self.dq)

    def mass_matrix(self, q: Any, theta: Any) -> Any:
        """M(q, theta) by the composite-rigid-body algorithm (Featherstone 2008, Table 6.2), (n, n): the same
        matrix as :attr:`M`, written for interval enclosures.  The inertial parameters of the bodies from k on are
        carried into frame k - 1 (mass, first moment R h + m p, inertia about the new origin by the parallel-axis
        theorem, R I R^T by :func:`_congruence`); then M_jj = a_j . I_j a_j and, for i < j, the torque on joint i
        of the force (a_j x h_j, I_j a_j) of the bodies from j on, carried up to frame i."""
        n = self.n
        turn = [_rotation(self.axes[k], q[k]) for k in range(n)]  # each joint's rotation, built once for both passes
        comp: list[Any] = [None] * n
        comp[n - 1] = _inertia(theta, n - 1)
        for k in range(n - 1, 0, -1):
            m, h, I = comp[k]
            pl = self._placements[k]
            Rp, p = ca.DM(pl.rotation), ca.DM(pl.translation)
            hr = ca.mtimes(Rp, ca.mtimes(turn[k], h))
            J = ca.mtimes(ca.mtimes(Rp, _congruence(self.axes[k], q[k], I)), Rp.T)
            shift = m * (ca.dot(p, p) * ca.DM.eye(3) - ca.mtimes(p, p.T))
            shift = shift + 2 * ca.dot(p, hr) * ca.DM.eye(3) - ca.mtimes(p, hr.T) - ca.mtimes(hr, p.T)
            m0, h0, I0 = _inertia(theta, k - 1)
            comp[k - 1] = (m + m0, hr + m * p + h0, J + shift + I0)
        M: list[list[Any]] = [[None] * n for _ in range(n)]
        for j in range(n):
            _, h, I = comp[j]
            a = ca.DM(self.axes[j])
            moment, force = ca.mtimes(I, a), ca.cross(a, h)
            M[j][j] = ca.dot(a, moment)
            for i in range(j - 1, -1, -1):
                pl = self._placements[i + 1]
                R = ca.mtimes(ca.DM(pl.rotation), turn[i + 1])
                force = ca.mtimes(R, force)
                moment = ca.mtimes(R, moment) + ca.cross(ca.DM(pl.translation), force)
                M[i][j] = M[j][i] = ca.dot(ca.DM(self.axes[i]), moment)
        return ca.vertcat(*[ca.horzcat(*row) for row in M])

    @cached_property
    def enclosure_terms(self) -> ca.Function:
        """(q, dq, theta) -> (M, C, G) written for interval enclosures: M by :meth:`mass_matrix`, C its
        Christoffel symbols (:func:`christoffel`), G = dU/dq of :meth:`potential`.  The same functions as
        :attr:`M`, :attr:`C` and :attr:`G`; on the UR5 over its joint box their enclosures are about 3 (M) and
        90 (||G||^2) times narrower."""
        M = self.mass_matrix(self.q, self.theta)
        dM = [ca.jacobian(M[:, j], self.q) for j in range(self.n)]
        G = ca.gradient(self.potential(self.q, self.theta), self.q)
        return ca.Function("enclosure_terms", [self.q, self.dq, self.theta], [M, christoffel(dM, self.dq), G])

    @cached_property
    def dMdt(self) -> ca.SX:
        """dM/dt = sum_i dM/dq_i dq_i, (n, n)."""
        return ca.horzcat(*[ca.mtimes(self.dM[j], self.dq) for j in range(self.n)])

    def function(self, name: str) -> ca.Function:
        """CasADi Function (q, dq, theta) -> one of ``M``, ``C``, ``G``, ``Cv``, ``dMdt``."""
        cache = self.__dict__.setdefault("_functions", {})
        if name not in cache:
            cache[name] = ca.Function(
                name, [self.q, self.dq, self.theta], [getattr(self, name)], ["q", "dq", "theta"], [name]
            )
        return cache[name]

    def batch(self, name: str, q: Array, dq: Array | None = None, theta: Array | None = None) -> Array:
        """Evaluate at N samples: (N, n, n) for matrices, (N, n) for vectors."""
        Q = np.atleast_2d(np.asarray(q, dtype=float))
        D = np.zeros_like(Q) if dq is None else np.atleast_2d(np.asarray(dq, dtype=float))
        th = self.nominal if theta is None else np.asarray(theta, dtype=float)
        N = Q.shape[0]
        f = self.function(name).map(N, "serial")
        out = np.asarray(f(Q.T, D.T, th))
        rows, cols = getattr(self, name).shape
        if cols == 1:
            return out.T.reshape(N, rows)
        return out.reshape(rows, N, cols).transpose(1, 0, 2)

    def forward_dynamics(self, q: ca.SX, dq: ca.SX, tau: ca.SX, theta: ca.SX) -> ca.SX:
        """ddq = M^-1 (tau - C dq - G) as an SX expression (what Pinocchio's aba computes)."""
        f = ca.Function("terms", [self.q, self.dq, self.theta], [self.M, self.Cv, self.G])
        M, Cv, G = f(q, dq, theta)
        return ca.solve(M, tau - Cv - G)
