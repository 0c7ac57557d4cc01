"""Joint references: a source per kind of path, as CasADi functions of time that a compiled loop can tabulate.

A reference source (:class:`ReferenceSource`) gives phi_d(t), dphi_d(t) and ddphi_d(t) in the dynamics
model's coordinates as a CasADi function of t and a vector of numbers (the path, the geometry), so that
one compiled table serves every path of its kind.  Two sources:

* a robot's own closed-form IK, where it has one (:attr:`assc_verify.robot.Robot.reference`: the paper's
  circle on the paper's robot, :class:`assc_verify.robots.scorbot.reference.CircleIK`), exact;
* :class:`FourierReference` - any robot, any periodic workspace path: the CasADi inverse kinematics solved
  at ``samples`` points of one period and represented by its Fourier series, so that q_d, dq_d and ddq_d
  are exact derivatives of one smooth periodic function; the fit is checked by the forward kinematics
  between the samples (``task_error``).

The compiled engine tabulates a source ahead of its loop (:mod:`assc_verify.simulation.tables`).

Redundant arms (the UR5's six and the Panda's seven joints for a 3-D position) take, at each point of the
path, the solution closest to the robot's home pose: the iteration
q <- q + J^+ (p - FK(q)) + (I - J^+ J)(q_home - q) stops where FK(q) = p and q - q_home is orthogonal to the
self-motion directions, the first-order conditions of min ||q - q_home||^2 subject to FK(q) = p.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify._memo import KeptValues
from assc_verify.errors import KinematicsError, OptionError, SingularityError, StructureError
from assc_verify.kinematics.fk import CasadiKinematics
from assc_verify.kinematics.ik import IKOptions
from assc_verify.kinematics.paths import CirclePath
from assc_verify.model.angle_map import AngleMap

if TYPE_CHECKING:
    from assc_verify.robot import Robot

Array = NDArray[np.float64]
HARMONICS = 24
"""Fourier harmonics of the joint reference kept (the IK of a smooth circle decays far faster)."""


class ReferenceSource(Protocol):
    """What the compiled engine needs of a joint reference.

    Attributes:
        n: joints.
        structure: what the reference's expressions are built from besides :meth:`vector` (two sources with
            equal structures share their compiled tables).
    """

    @property
    def n(self) -> int: ...

    @property
    def structure(self) -> tuple[Any, ...]: ...

    def vector(self) -> Array:
        """The numbers of this reference: the second input of :meth:`function`."""
        ...

    def function(self) -> ca.Function:
        """(t, r) -> (phi_d, dphi_d, ddphi_d), (n, 1) each, as an SX function."""
        ...


# ---------------------------------------------------------------------------------------------------------------
# any robot, any periodic path: the Fourier series of the Newton IK
# ---------------------------------------------------------------------------------------------------------------


def casadi_reference(t: Any, r: Any, n: int, harmonics: int) -> tuple[Any, Any, Any]:
    """(q_d, dq_d, ddq_d) as CasADi expressions of t and the vector of :meth:`FourierReference.vector`."""
    om, ph = r[0], r[1]
    a0 = r[2 : 2 + n]
    A = ca.reshape(r[2 + n : 2 + n + harmonics * n], harmonics, n)
    B = ca.reshape(r[2 + n + harmonics * n : 2 + n + 2 * harmonics * n], harmonics, n)
    k = ca.DM(np.arange(1, harmonics + 1))
    th = om * t + ph
    c, s = ca.cos(k * th), ca.sin(k * th)
    q = a0 + ca.mtimes(A.T, c) + ca.mtimes(B.T, s)
    dq = ca.mtimes(A.T, -(k * om) * s) + ca.mtimes(B.T, (k * om) * c)
    ddq = -ca.mtimes(A.T, (k * om) ** 2 * c) - ca.mtimes(B.T, (k * om) ** 2 * s)
    return q, dq, ddq


@dataclass(frozen=True)
class FourierReference:
    """q_d(t) = a0 + sum_k a_k cos(k th) + b_k sin(k th), th = 2 pi t / period + phase, for n joints.

    Attributes:
        period: [s].
        phase: [rad].
        a0: (n,) [rad].
        a, b: (K, n) [rad].
        task_error: largest |FK(q_d) - p| at points between the IK samples [m].
        path: the workspace path it follows.
        angle_map: phi = T q, the coordinates :meth:`function` gives the reference in (default identity).
    """

    period: float
    phase: float
    a0: Array
    a: Array
    b: Array
    task_error: float
    path: Any = field(repr=False, default=None)
    angle_map: AngleMap | None = field(repr=False, default=None)

    @property
    def n(self) -> int:
        return int(self.a0.size)

    @property
    def structure(self) -> tuple[Any, ...]:
        T = np.eye(self.n) if self.angle_map is None else self.angle_map.T
        return ("fourier", self.n, int(self.a.shape[0]), np.asarray(T, dtype=float).tobytes())

    def vector(self) -> Array:
        """The numbers as one input of the compiled table: (omega, phase, a0, a (column-major), b)."""
        return np.concatenate([[2 * np.pi / self.period, self.phase], self.a0, self.a.ravel("F"), self.b.ravel("F")])

    def function(self) -> ca.Function:
        n, harmonics = self.n, int(self.a.shape[0])
        T = ca.DM(np.eye(n) if self.angle_map is None else self.angle_map.T)
        t, r = ca.SX.sym("t"), ca.SX.sym("r", 2 + n + 2 * harmonics * n)
        q, dq, ddq = casadi_reference(t, r, n, harmonics)
        return ca.Function("fourier_reference", [t, r], [ca.mtimes(T, q), ca.mtimes(T, dq), ca.mtimes(T, ddq)])

    def numpy(self, t: Array) -> tuple[Array, Array, Array]:
        """(q_d, dq_d, ddq_d) at times t, (N, n) each, in the URDF's joint angles q."""
        om = 2 * np.pi / self.period
        k = np.arange(1, self.a.shape[0] + 1)
        th = om * np.asarray(t, dtype=float)[:, None] + self.phase
        c, s = np.cos(th * k), np.sin(th * k)
        q = self.a0 + c @ self.a + s @ self.b
        dq = (s * -(k * om)) @ self.a + (c * (k * om)) @ self.b
        ddq = -(c * (k * om) ** 2) @ self.a - (s * (k * om) ** 2) @ self.b
        return q, dq, ddq


def default_path(robot: Robot) -> CirclePath:
    """The path a robot follows by default: its own task (:attr:`Robot.task`, the paper's circle on the paper's
    robot), else :func:`workspace_circle`."""
    task = getattr(robot, "task", None)
    return task if task is not None else workspace_circle(robot)


def workspace_circle(robot: Robot, radius: float = 0.05, period: float = 50.0, normal: Any = None) -> CirclePath:
    """The paper's circle (radius 0.05 m, period 50 s) moved to the robot: centred on its tool at the home pose.

    The plane's normal is, by default, the direction in which the tool moves least at the home pose
    (the eigenvector of J J^T with the smallest eigenvalue, J the position Jacobian), so the circle
    lies where the arm is most mobile (in the plane of a planar arm).
    """
    centre = robot.tool_position(robot.home)
    if robot.n < 2:
        raise StructureError(
            robot.source,
            f"{robot.name} has {robot.n} moving joint; a circle needs at least 2 (its tool moves on an arc)",
        )
    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    _, J = kin.jacobian(np.asarray(robot.home, dtype=float)[None])
    w, V = np.linalg.eigh(J[0] @ J[0].T)
    sv = np.sqrt(np.clip(w, 0.0, None))
    threshold = IKOptions().sigma_tol  # the singularity threshold of the paper's trajectory
    if sv[-2] < threshold:  # the circle's plane needs two directions of motion
        raise SingularityError(
            None,
            centre,
            f"{robot.name} is singular at its home pose (the tool's position Jacobian has singular values "
            f"{', '.join(f'{x:.3g}' for x in sv[::-1])} m/rad; the circle needs two above {threshold:g})",
        )
    if normal is None:
        normal = V[:, 0]
    return CirclePath.in_plane(centre, radius, period, normal)


def _ik_step(kin: CasadiKinematics, n: int) -> ca.Function:
    q, p, qh = ca.SX.sym("q", n), ca.SX.sym("p", 3), ca.SX.sym("qh", n)
    pk, J = kin.fk_jac(q)
    if n >= 3:  # right inverse; for n = 3 it is J^-1
        Jp = ca.mtimes(J.T, ca.inv(ca.mtimes(J, J.T)))
    else:  # a planar arm: least squares in its plane (the path lies in it)
        Jp = ca.mtimes(ca.inv(ca.mtimes(J.T, J)), J.T)
    N = ca.DM.eye(n) - ca.mtimes(Jp, J)
    q_next = q + ca.mtimes(Jp, p - pk) + (ca.mtimes(N, qh - q) if n > 3 else 0)
    return ca.Function("ik_step", [q, p, qh], [q_next, ca.norm_2(p - pk)])


_FOURIER = KeptValues(16)
"""The references solved in this process (the report's experiment asks for the same one some 600 times)."""


def _path_key(path: Any) -> tuple[Any, ...] | None:
    """What a circle's reference depends on of it, or None for another path (not kept)."""
    if not isinstance(path, CirclePath):
        return None
    return (
        np.asarray(path.centre, dtype=float).tobytes(), float(path.radius), float(path.period),
        np.asarray(path.u, dtype=float).tobytes(), np.asarray(path.w, dtype=float).tobytes(), float(path.phase),
    )  # fmt: skip


def fourier_reference(
    robot: Robot, path: CirclePath, *, samples: int = 256, harmonics: int = HARMONICS, tol: float = 1e-12
) -> FourierReference:
    """Solve the IK of one period of ``path`` at ``samples`` points and fit its Fourier series.

    The reference is given in the robot's model coordinates (its angle map).  A circle's reference is kept for
    the robot (by its model's digest) and handed back on the next call, its arrays read-only.

    Raises:
        KinematicsError: a point is not reached to ``tol`` metres, or the solution does not
            return to itself after one period (the path crosses a branch).
    """
    pk = _path_key(path)
    key = None if pk is None else (id(robot), robot.digest, pk, samples, harmonics, tol)
    if key is not None and (kept := _FOURIER.get(key)) is not None:
        return kept  # type: ignore[no-any-return]
    ref = _solve_fourier(robot, path, samples, harmonics, tol)
    for a in (ref.a0, ref.a, ref.b):
        a.setflags(write=False)
    if key is not None:
        _FOURIER.put(key, ref, robot)
    return ref


def _solve_fourier(robot: Robot, path: CirclePath, samples: int, harmonics: int, tol: float) -> FourierReference:
    n = robot.n
    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    step = _ik_step(kin, n)
    ts = np.arange(samples) / samples * path.period
    P, _, _ = path.evaluate(ts)
    q = np.array(robot.home, dtype=float)
    Q = np.empty((samples, n))
    for i in range(samples + 1):
        target = P[i % samples]
        for _ in range(100):
            q_next, res = step(q, target, robot.home)
            q = np.asarray(q_next).ravel()
            if float(res) < tol * 1e-2:
                break
        if not np.all(np.isfinite(q)):
            raise SingularityError(
                float(ts[i % samples]), target, f"the IK diverged on {robot.name}: the path meets a singularity"
            )
        if not float(res) <= tol:
            raise KinematicsError(float(ts[i % samples]), target, f"IK residual {float(res):.3g} m on {robot.name}")
        if i < samples:
            Q[i] = q
        elif np.abs(q - Q[0]).max() > 1e-8:
            raise KinematicsError(0.0, target, "the IK does not return to its start after one period")
    C = np.fft.rfft(Q, axis=0) / samples
    if harmonics >= samples // 2:
        raise OptionError("harmonics", harmonics, f"must be < samples/2 = {samples // 2}")
    a0 = C[0].real
    a = 2 * C[1 : harmonics + 1].real
    b = -2 * C[1 : harmonics + 1].imag
    ref = FourierReference(path.period, 0.0, a0, a, b, 0.0, path, robot.angle_map)
    tm = (np.arange(samples) + 0.5) / samples * path.period
    qm, _, _ = ref.numpy(tm)
    err = float(np.abs(kin.position(qm) - path.evaluate(tm)[0]).max())
    return FourierReference(path.period, 0.0, a0, a, b, err, path, robot.angle_map)


REFERENCES = ("auto", "fourier")
"""How :func:`reference_source` takes the joint reference: ``auto``, the robot's closed-form IK where it has one for
the path (:attr:`Robot.reference`), else the Fourier series of its Newton IK; ``fourier``, always the latter."""


def reference_source(robot: Robot, path: Any, elbow: str = "up", kind: str = "auto") -> ReferenceSource:
    """The joint reference of ``path`` (default the robot's own, :func:`default_path`) on ``robot``.

    Raises:
        OptionError: ``kind`` not in :data:`REFERENCES`.
        KinematicsError, SingularityError: a path the robot's IK cannot follow.
    """
    if kind not in REFERENCES:
        raise OptionError("reference", kind, f"unknown; choose one of {', '.join(REFERENCES)}")
    path = default_path(robot) if path is None else path
    source = robot.reference(path, elbow) if kind == "auto" and robot.reference is not None else None
    return source if source is not None else fourier_reference(robot, path)
