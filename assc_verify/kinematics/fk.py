"""Forward kinematics in CasADi, built from a Pinocchio model.

:class:`CasadiKinematics` walks the joint chain from the universe to a frame
(joint placements and joint axes as Pinocchio holds them), so it serves any
serial chain of 1-DoF revolute joints, not only the Scorbot.  It yields the
frame's position p(q), its Jacobian J(q) = dp/dq and the acceleration bias
dJ/dt dq, all by CasADi's automatic differentiation.  Mapped (vectorised)
versions evaluate N samples in one call.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import as_samples
from assc_verify.compiled import SampleMap
from assc_verify.errors import StructureError
from assc_verify.model.pinocchio_model import RigidBodyModel

Array = NDArray[np.float64]


def _rotation(axis: Array, angle: Any) -> Any:
    """Rodrigues' rotation about a unit axis by a (symbolic) angle."""
    K = ca.DM([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return ca.DM.eye(3) + ca.sin(angle) * K + (1.0 - ca.cos(angle)) * ca.mtimes(K, K)


class CasadiKinematics:
    """Position kinematics of one frame of a Pinocchio model, in CasADi.

    Args:
        model: the wrapped Pinocchio model.
        frame: name of the frame whose origin is tracked (default ``"wrist"``).

    Raises:
        StructureError: the frame is missing, or a joint on its chain is not a
            1-DoF revolute joint.
    """

    def __init__(self, model: RigidBodyModel, frame: str = "wrist") -> None:
        m = model.model
        if not m.existFrame(frame):
            raise StructureError(model.source, f"has no frame {frame!r} (frames: {', '.join(model.frame_names())})")
        fr = m.frames[m.getFrameId(frame)]
        chain = []
        j = int(fr.parentJoint)
        while j > 0:
            chain.append(j)
            j = int(m.parents[j])
        chain.reverse()
        self.joint_names = [m.names[i] for i in chain]
        self.nq = int(m.nq)
        self.source = model.source
        self.frame = frame
        q = ca.SX.sym("q", self.nq)
        dq = ca.SX.sym("dq", self.nq)
        R = ca.SX.eye(3)
        p = ca.SX.zeros(3)
        self.axes: list[Array] = []
        for i in chain:
            jm = m.joints[i]
            jd = jm.createData()
            jm.calc(jd, np.zeros(jm.nq))
            S = np.asarray(jd.S).ravel()
            if jm.nq != 1 or jm.nv != 1 or np.linalg.norm(S[:3]) > 0 or abs(np.linalg.norm(S[3:]) - 1.0) > 1e-12:
                raise StructureError(
                    model.source, f"joint {m.names[i]} ({jm.shortname()}) is not a 1-DoF revolute joint"
                )
            axis = S[3:]
            self.axes.append(axis)
            placement = m.jointPlacements[i]
            p = p + ca.mtimes(R, ca.DM(placement.translation))
            R = ca.mtimes(ca.mtimes(R, ca.DM(placement.rotation)), _rotation(axis, q[jm.idx_q]))
        p = p + ca.mtimes(R, ca.DM(fr.placement.translation))
        J = ca.jacobian(p, q)
        bias = ca.jtimes(ca.mtimes(J, dq), q, dq)
        self._q, self._p, self._J = q, p, J
        self.fk = ca.Function("fk", [q], [p], ["q"], ["p"])
        self.fk_jac = ca.Function("fk_jac", [q], [p, J], ["q"], ["p", "J"])
        self.bias = ca.Function("bias", [q, dq], [bias], ["q", "dq"], ["dJdq"])

    def newton_step(self) -> ca.Function:
        """(q, p_target) -> (q_next, residual norm): one Newton step on FK(q) = p_target (square chains)."""
        if self.nq != 3:
            raise StructureError(self.source, f"position IK needs 3 joints on the chain, found {self.nq}")
        target = ca.SX.sym("p_target", 3)
        r = self._p - target
        q_next = self._q - ca.solve(self._J, r)
        return ca.Function("newton", [self._q, target], [q_next, ca.norm_2(r)])

    def refine_function(self, newton_steps: int = 2) -> ca.Function:
        """(q0, p, dp, ddp) -> (q, residual, J, dq, ddq) in one call.

        ``newton_steps`` Newton steps from q0 towards FK(q) = p, then, at the
        final q: the residual |FK(q) - p|, J, dq = J^-1 dp and
        ddq = J^-1 (ddp - dJ/dt dq).  This fuses what a path needs into one
        evaluation (the IK's batch pass), for square chains only.
        """
        if self.nq != 3:
            raise StructureError(self.source, f"position IK needs 3 joints on the chain, found {self.nq}")
        q0 = ca.SX.sym("q0", 3)
        target, v, a = ca.SX.sym("p", 3), ca.SX.sym("dp", 3), ca.SX.sym("ddp", 3)
        q = q0
        for _ in range(newton_steps):
            pk, Jk = self.fk_jac(q)
            q = q - ca.solve(Jk, pk - target)
        pk, Jk = self.fk_jac(q)
        dq = ca.solve(Jk, v)
        ddq = ca.solve(Jk, a - self.bias(q, dq))
        return ca.Function(
            "ik_refine",
            [q0, target, v, a],
            [q, ca.norm_2(pk - target), ca.vec(Jk), dq, ddq],
            ["q0", "p", "dp", "ddp"],
            ["q", "residual", "J", "dq", "ddq"],
        )

    def sample_map(self, f: ca.Function, n: int) -> SampleMap:
        """``f`` evaluated at n samples (two threads for large n), built once per (f, n)."""
        cache = self.__dict__.setdefault("_map_cache", {})
        key = (f.name(), n)
        if key not in cache:
            cache[key] = SampleMap(f, n)
        return cache[key]

    def position(self, q: ArrayLike) -> Array:
        """p(q), (3,) or (N, 3) [m]."""
        Q, single = as_samples(q, "q", self.nq)
        (out,) = self.sample_map(self.fk, Q.shape[0])(Q)
        return out[0] if single else out

    def jacobian(self, q: ArrayLike) -> tuple[Array, Array]:
        """(p, J) at N samples: (N, 3) [m] and (N, 3, nq) [m/rad]."""
        Q, _ = as_samples(q, "q", self.nq)
        n = Q.shape[0]
        P, J = self.sample_map(self.fk_jac, n)(Q)
        return P, J
