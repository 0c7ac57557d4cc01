"""A URDF model through Pinocchio, in the URDF's joint angles q.

:class:`RigidBodyModel` wraps a ``pin.Model`` and its ``pin.Data`` (nothing
is attached to either).  Its methods evaluate Pinocchio's algorithms at N
samples at once and return time-major arrays: M (crba), C
(computeCoriolisMatrix), G (computeGeneralizedGravity), C dq (rnea at zero
acceleration minus gravity) and the exact derivative of M with respect to q
(computeRNEADerivatives on a copy of the model without gravity: at zero
velocity, tau = M(q) a, so d tau/dq at a = e_j is column j of dM/dq).

Friction is not part of Pinocchio's RNEA; the URDF's ``<dynamics>`` values
are exposed as :attr:`RigidBodyModel.damping` and :attr:`friction`.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import as_samples
from assc_verify.errors import ShapeError, StructureError, UrdfError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.urdf_io import captured_c_stderr, check_urdf_file, unmodelled_tags

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JointInfo:
    """One joint of a Pinocchio model: name, Pinocchio type and its parent joint's index."""

    name: str
    kind: str
    parent: int
    nq: int
    nv: int


UNBOUNDED = 1e16
"""The joint limit [rad] a continuous joint's revolute copy gets: what shipped URDFs write for "unbounded"."""


MAX_DEPTH = 200
"""The deepest nesting of XML elements a URDF with a continuous joint may have to be copied (Python's copy and
serialiser recurse once per level; a URDF's elements nest four or five deep)."""


def revolute_copies(root: ET.Element, source: str = "<urdf>") -> tuple[str, list[str]]:
    """The URDF with each continuous joint as a revolute joint without limits (+/- :data:`UNBOUNDED`, its
    effort and velocity limits kept), and the names of those joints.

    A continuous joint is a revolute joint whose angle is not bounded.  Pinocchio models it by the angle's
    cosine and sine (two configuration coordinates for one degree of freedom); as a revolute copy it has one
    angle, as every joint of the library's chains, and the same dynamics.
    """
    import copy

    if not any(j.get("type") == "continuous" for j in root.iter("joint")):
        return "", []  # nothing to copy (and a deeply nested file is not walked by the recursive copy below)
    depth, stack = 0, [(root, 1)]
    while stack:  # how deep the elements nest, without recursion
        node, d = stack.pop()
        depth = max(depth, d)
        stack.extend((child, d + 1) for child in node)
    if depth > MAX_DEPTH:
        raise UrdfError(source, f"its elements nest {depth} levels deep (a URDF's a few): not copied")
    tree = copy.deepcopy(root)
    names = []
    for joint in tree.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        names.append(joint.get("name", "?"))
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
        limit.set("lower", f"{-UNBOUNDED:g}")
        limit.set("upper", f"{UNBOUNDED:g}")
    return ET.tostring(tree, encoding="unicode"), names


class RigidBodyModel:
    """A Pinocchio model and data built from a URDF.

    Args:
        model: a Pinocchio model (it is copied, not modified).
        source: where it came from (for messages).
    """

    def __init__(self, model: pin.Model, source: str = "<model>", notes: list[str] | None = None) -> None:
        self._model = pin.Model(model)
        self.notes = list(notes or [])
        # what the URDF declares that the model leaves out (urdf_io.unmodelled_tags)
        self._data = self._model.createData()
        self._model_no_gravity = pin.Model(model)
        self._model_no_gravity.gravity = pin.Motion.Zero()
        self._data_no_gravity = self._model_no_gravity.createData()
        self.source = source

    def set_gravity(self, g: float) -> None:
        """Gravity of magnitude ``g`` [m/s^2] along -z (a URDF does not carry it; Pinocchio's default is 9.81)."""
        from assc_verify._check import real_number

        g = real_number("g", g)
        if not (math.isfinite(g) and g >= 0):
            from assc_verify.errors import ParameterError

            raise ParameterError("g", g, "must be finite and >= 0 [m/s^2]")
        self._model.gravity = pin.Motion(np.array([0.0, 0.0, -g]), np.zeros(3))

    @classmethod
    def from_urdf(cls, path: str | os.PathLike[str]) -> RigidBodyModel:
        """Load a URDF with Pinocchio (fixed base).

        Raises:
            UrdfError: unreadable or malformed file, or a file Pinocchio rejects;
                the message carries the parser's own words.
        """
        text = check_urdf_file(path)
        root = ET.fromstring(text)
        notes = unmodelled_tags(root)
        xml, continuous = revolute_copies(root, str(path))
        notes += [f"joint {j} is continuous: modelled as a revolute joint without limits" for j in continuous]
        with captured_c_stderr() as err:
            try:
                model = pin.buildModelFromUrdf(str(path)) if not continuous else pin.buildModelFromXML(xml)
            except (ValueError, RuntimeError) as exc:
                failure: Exception | None = exc
            else:
                failure = None
        if failure is not None:
            detail = " ".join(line.strip() for line in "".join(err).splitlines() if line.strip().startswith("Error"))
            raise UrdfError(str(path), f"Pinocchio cannot build a model ({detail or failure})") from failure
        return cls(model, str(path), notes)

    # ------------------------------------------------------------------ description
    @property
    def model(self) -> pin.Model:
        """A copy of the wrapped Pinocchio model (the wrapper's own stays untouched)."""
        return pin.Model(self._model)

    @property
    def nq(self) -> int:
        """The configuration's dimension (Pinocchio's ``nq``)."""
        return int(self._model.nq)

    @property
    def nv(self) -> int:
        """The velocity's dimension (Pinocchio's ``nv``)."""
        return int(self._model.nv)

    @property
    def joints(self) -> list[JointInfo]:
        """Every joint except the universe."""
        m = self._model
        return [
            JointInfo(m.names[i], m.joints[i].shortname(), int(m.parents[i]), int(m.joints[i].nq), int(m.joints[i].nv))
            for i in range(1, m.njoints)
        ]

    @property
    def lower(self) -> Array:
        """Lower position limits, shape (nq,) [rad or m]."""
        return np.array(self._model.lowerPositionLimit, dtype=float)

    @property
    def upper(self) -> Array:
        """Upper position limits, shape (nq,)."""
        return np.array(self._model.upperPositionLimit, dtype=float)

    @property
    def velocity_limit(self) -> Array:
        """Velocity limits, shape (nv,) [rad/s]."""
        return np.array(self._model.velocityLimit, dtype=float)

    @property
    def damping(self) -> Array:
        """The URDF's ``<dynamics damping>`` per joint, shape (nv,)."""
        return np.array(self._model.damping, dtype=float)

    @property
    def friction(self) -> Array:
        """The URDF's ``<dynamics friction>`` per joint, shape (nv,)."""
        return np.array(self._model.friction, dtype=float)

    def frame_names(self) -> list[str]:
        """The names of the model's frames, in Pinocchio's order."""
        return [f.name for f in self._model.frames]

    def require_paper_structure(self) -> None:
        """Check the structure eq. (18) is written for: three revolute joints in series, fixed base.

        Raises:
            StructureError: naming what differs.
        """
        joints = self.joints
        coupled = [n for n in self.notes if n.startswith("<mimic>")]
        if coupled:
            raise StructureError(self.source, f"{coupled[0]}; eq. (18) has three independent joints")
        if len(joints) != 3 or self.nq != 3 or self.nv != 3:
            names = ", ".join(f"{j.name} ({j.kind})" for j in joints) or "none"
            raise StructureError(
                self.source,
                f"has {len(joints)} joints, nq={self.nq}, nv={self.nv} [{names}]; expected 3 revolute joints",
            )
        for i, j in enumerate(joints, start=1):
            revolute = j.kind.startswith("JointModelR") and not j.kind.startswith("JointModelRUB")
            if not revolute or j.nq != 1:
                raise StructureError(self.source, f"joint {j.name} is {j.kind}; expected a 1-DoF revolute joint")
            if j.parent != i - 1:
                raise StructureError(
                    self.source, f"joint {j.name} hangs from joint {j.parent}; expected a serial chain"
                )

    # ------------------------------------------------------------------ dynamics
    def _q(self, q: ArrayLike, name: str = "q") -> tuple[Array, bool]:
        return as_samples(q, name, self.nq)

    def _per_sample(
        self,
        algorithm: Callable[..., Any],
        out_shape: tuple[int, ...],
        q: ArrayLike,
        *rates: tuple[str, ArrayLike],
        gravity: bool = True,
    ) -> Array:
        """Run one Pinocchio algorithm at every sample.

        Pinocchio's Python bindings evaluate one configuration per call, so the
        samples are looped over here; the arrays it returns are views into
        ``pin.Data`` and are copied out.

        Args:
            algorithm: e.g. ``pin.crba``, called as algorithm(model, data, q, *rates).
            out_shape: shape of one result.
            q: (nq,) or (N, nq).
            rates: (name, array) pairs of (nv,) or (N, nv) arguments after q.
            gravity: use the model with gravity (else the gravity-free copy).
        """
        Q, single = self._q(q)
        R = [as_samples(x, name, self.nv)[0] for name, x in rates]
        for name, x in zip(rates, R, strict=True):
            if x.shape[0] != Q.shape[0]:
                raise ShapeError(name[0], x.shape, f"({Q.shape[0]}, {self.nv}) like q")
        m, d = (self._model, self._data) if gravity else (self._model_no_gravity, self._data_no_gravity)
        out = np.empty((Q.shape[0], *out_shape))
        for k in range(Q.shape[0]):
            out[k] = algorithm(m, d, Q[k], *(x[k] for x in R))
        return out[0] if single else out

    def mass_matrix(self, q: ArrayLike) -> Array:
        """M(q) by crba, shape (nv, nv) or (N, nv, nv) [kg m^2]."""
        return self._per_sample(pin.crba, (self.nv, self.nv), q)

    def coriolis_matrix(self, q: ArrayLike, dq: ArrayLike) -> Array:
        """C(q, dq) by computeCoriolisMatrix, shape (nv, nv) or (N, nv, nv) [kg m^2/s]."""
        return self._per_sample(pin.computeCoriolisMatrix, (self.nv, self.nv), q, ("dq", dq))

    def gravity(self, q: ArrayLike) -> Array:
        """G(q) by computeGeneralizedGravity, shape (nv,) or (N, nv) [N m]."""
        return self._per_sample(pin.computeGeneralizedGravity, (self.nv,), q)

    def rnea(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> Array:
        """Inverse dynamics M ddq + C dq + G (no friction), shape (nv,) or (N, nv) [N m]."""
        return self._per_sample(pin.rnea, (self.nv,), q, ("dq", dq), ("ddq", ddq))

    def coriolis_vector(self, q: ArrayLike, dq: ArrayLike) -> Array:
        """C(q, dq) dq by the recursive Newton-Euler route, without gravity [N m]."""
        zero = np.zeros_like(np.asarray(dq, dtype=float))
        return self._per_sample(pin.rnea, (self.nv,), q, ("dq", dq), ("ddq", zero), gravity=False)

    def potential_energy(self, q: ArrayLike) -> Array:
        """Gravitational potential energy, shape () or (N,) [J]."""
        return self._per_sample(pin.computePotentialEnergy, (), q)

    def mass_matrix_jacobian(self, q: ArrayLike) -> Array:
        """Exact dM/dq: D[..., i, j, k] = dM_ij / dq_k, shape (N, nv, nv, nv).

        From computeRNEADerivatives at zero velocity without gravity, where
        tau = M(q) a: d tau / dq at a = e_j is dM[:, j]/dq.
        """
        Q, single = self._q(q)
        n = self.nv
        out = np.empty((Q.shape[0], n, n, n))
        m, d = self._model_no_gravity, self._data_no_gravity
        zero = np.zeros(n)
        eye = np.eye(n)
        for k in range(Q.shape[0]):
            for j in range(n):
                dtau_dq, _, _ = pin.computeRNEADerivatives(m, d, Q[k], zero, eye[j])
                out[k, :, j, :] = dtau_dq
        return out[0] if single else out

    def mass_matrix_dot(self, q: ArrayLike, dq: ArrayLike, D: Array | None = None) -> Array:
        """Exact dM/dt = sum_k dM/dq_k dq_k, shape (N, nv, nv).

        Args:
            q, dq: (N, nq), (N, nv).
            D: precomputed :meth:`mass_matrix_jacobian` (optional).
        """
        Q, single = self._q(q)
        V, _ = as_samples(dq, "dq", self.nv)
        if D is None:
            D = self.mass_matrix_jacobian(Q)
        out = np.einsum("nijk,nk->nij", D, V)
        return out[0] if single else out

    def friction_torque(self, dq: ArrayLike, angle_map: AngleMap) -> Array:
        """Joint torques of the URDF's ``<dynamics>`` friction, shape (nv,) or (N, nv) [N m].

        The tags hold eq. (18)'s coefficients on the paper's absolute rates
        dphi = T dq (viscous ``damping`` and Coulomb ``friction``, sgn(0) = 0);
        the torque on the URDF's joints is T^T F(dphi).
        """
        V, single = as_samples(dq, "dq", self.nv)
        dphi = angle_map.phi_from_q(V)
        F_phi = self.damping[None, :] * dphi + self.friction[None, :] * np.sign(dphi)
        out = angle_map.tau_q_from_phi(F_phi)
        return out[0] if single else out


__all__ = ["JointInfo", "RigidBodyModel", "UrdfError", "StructureError"]
