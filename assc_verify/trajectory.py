"""Reference paths and their joint-space samples.

A path is anything with ``evaluate(t) -> (p, dp, ddp)``, each (N, 3) in
metres, m/s and m/s^2 for times t (N,) in seconds.  Provided:

* :class:`CirclePath` — any circle: centre, radius, plane (two orthonormal
  in-plane vectors), period and phase (a robot plug-in gives its task as one:
  the paper's robot its eq. (19));
* :class:`LinePath` — a straight segment with a minimum-jerk time law;
* :class:`CallablePath` — any user function returning (p, dp, ddp).

:func:`sample_trajectory` samples a path at a rate and solves the inverse
kinematics of a robot's tool with exact rates, returning a
:class:`JointTrajectory` in both the URDF's joint angles q and the robot's
dynamics coordinates phi = T q.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from assc_verify._check import positive_number
from assc_verify.errors import ArgumentTypeError, OptionError, ResourceError
from assc_verify.kinematics.ik import IKOptions, PathIK

# the paths live in kinematics.paths (kinematics.references reads them too); re-exported here, where users find them
from assc_verify.kinematics.paths import CallablePath as CallablePath
from assc_verify.kinematics.paths import CartesianPath
from assc_verify.kinematics.paths import CirclePath as CirclePath
from assc_verify.kinematics.paths import LinePath as LinePath
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robot import Robot, require_robot

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JointTrajectory:
    """A sampled Cartesian path and its joint references.

    All arrays are time-major: t (N,), the rest (N, 3) unless noted.

    Attributes:
        t: [s].
        p, dp, ddp: Cartesian wrist point [m, m/s, m/s^2].
        q, dq, ddq: URDF joint angles [rad, rad/s, rad/s^2].
        phi, dphi, ddphi: the paper's absolute angles (phi = T q).
        fk_residual: |FK(q) - p| by Pinocchio's forward kinematics, (N,) [m].
        sigma_min: smallest singular value of the Jacobian, (N,) [m/rad].
        elbow: branch, ``"up"`` or ``"down"``.
        within_limits: every sample inside the URDF's joint limits.
        wall_time_s: time to sample and solve [s].
    """

    t: Array
    p: Array
    dp: Array
    ddp: Array
    q: Array
    dq: Array
    ddq: Array
    phi: Array
    dphi: Array
    ddphi: Array
    fk_residual: Array
    sigma_min: Array
    elbow: str
    within_limits: bool
    wall_time_s: float

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    def summary(self) -> dict[str, Any]:
        """The figures of ``assc-verify trajectory --json``."""
        return {
            "n_samples": self.n_samples,
            "duration_s": float(self.t[-1] - self.t[0]),
            "elbow": self.elbow,
            "max_fk_residual": float(self.fk_residual.max()),
            "min_singular_value": float(self.sigma_min.min()),
            "t_min_singular_value": float(self.t[int(np.argmin(self.sigma_min))]),
            "within_limits": self.within_limits,
            "phi_min": self.phi.min(axis=0).tolist(),
            "phi_max": self.phi.max(axis=0).tolist(),
            "dphi_max_abs": np.abs(self.dphi).max(axis=0).tolist(),
            "ddphi_max_abs": np.abs(self.ddphi).max(axis=0).tolist(),
            "wall_time_s": self.wall_time_s,
        }

    def csv_rows(self) -> tuple[list[str], Array]:
        """Header and (N, 10) data: t and the paper's phi, dphi, ddphi."""
        header = ["t"] + [f"{n}{i}" for n in ("phi", "dphi", "ddphi") for i in (1, 2, 3)]
        return header, np.column_stack([self.t, self.phi, self.dphi, self.ddphi])


MAX_SAMPLES = 10_000_000
"""Samples one trajectory may hold (about 1 KB each in the IK's arrays)."""


def sample_times(duration: float, rate: float, start: float = 0.0) -> Array:
    """Uniform times from ``start`` to ``start + duration`` inclusive at ``rate`` Hz.

    The last sample is the last multiple of 1/rate that does not pass the end, so the samples
    never go past ``start + duration``.

    Raises:
        OptionError: non-positive duration or rate, fewer than two samples, or more than
            :data:`MAX_SAMPLES` (a :class:`ResourceError`).
    """
    duration = positive_number("duration", duration, "[s]")
    rate = positive_number("rate", rate, "[Hz]")
    intervals = duration * rate
    if intervals + 1 > MAX_SAMPLES + 0.5:  # before rounding: the product may overflow to inf
        raise ResourceError(
            "rate",
            rate,
            f"gives {intervals + 1:.3g} samples over {duration:g} s; at most {MAX_SAMPLES:,} "
            "(the IK holds all in memory)",
        )
    n = int(np.floor(intervals * (1 + 1e-12))) + 1
    if n < 2:
        raise OptionError(
            "rate", rate, f"gives fewer than two samples in {duration:g} s (needs >= {1 / duration:g} Hz)"
        )
    return start + np.arange(n) / rate


def sample_trajectory(
    path: CartesianPath | None = None,
    *,
    duration: float = 50.0,
    rate: float = 100.0,
    elbow: str = "up",
    robot: Robot,
    options: IKOptions | None = None,
) -> JointTrajectory:
    """Sample a Cartesian path and solve the IK with exact rates.

    Args:
        path: the reference (default: the robot's task, :attr:`~assc_verify.robot.Robot.task`; on the paper's
            robot eq. (19)'s circle).
        duration: [s].
        rate: samples per second [Hz].
        elbow: ``"up"`` (default) or ``"down"``; overrides ``options.elbow``.  A robot without the paper's
            structure (:func:`has_paper_structure`) has no branches: its IK is the one nearest its home pose,
            held as a Fourier series (the reference its runs follow), and only ``"up"`` is accepted.
        robot: the robot: its URDF model, tool frame and angle map phi = T q.
        options: IK settings.  The robot's closed-form reach test (:attr:`~assc_verify.robot.Robot.reach`), where
            it has one, explains the points out of reach.

    Raises:
        OptionError: bad duration, rate or elbow.
        ArgumentTypeError: ``robot`` is not a Robot.
        UnreachableError, SingularityError, JointLimitError: the path cannot be followed.
    """
    t0 = time.perf_counter()
    if path is not None and not callable(getattr(path, "evaluate", None)):
        raise ArgumentTypeError("path", path, "a path with evaluate(t) -> (p, dp, ddp), e.g. CirclePath")
    robot = require_robot(robot)
    if elbow not in ("up", "down"):
        raise OptionError("elbow", elbow, "must be 'up' or 'down'")
    base = options or IKOptions()
    opts = IKOptions(**{**base.__dict__, "elbow": elbow})
    rb, angle_map = robot.rigid_body, robot.angle_map
    t = sample_times(duration, rate)
    if path is None:
        from assc_verify.kinematics.references import default_path

        path = default_path(robot)  # the robot's task, else a circle at its home pose
    if not has_paper_structure(robot):  # no elbow branches: the IK nearest the home pose, as a Fourier series
        if elbow != "up":
            raise OptionError(
                "elbow", elbow, f"chooses a branch of the paper's arm; {robot.name}'s IK follows the solution nearest "
                "its home pose"
            )  # fmt: skip
        return _sample_nearest_home(robot, path, t, t0)
    p, dp, ddp = path.evaluate(t)
    ik = PathIK(rb, robot.tool_frame, opts, reach=robot.reach)
    sol = ik.solve_path(t, p, dp, ddp)
    residual = pinocchio_fk_residual(rb, sol.q, p, robot.tool_frame)
    return JointTrajectory(
        t=t,
        p=p,
        dp=dp,
        ddp=ddp,
        q=sol.q,
        dq=sol.dq,
        ddq=sol.ddq,
        phi=angle_map.phi_from_q(sol.q),
        dphi=angle_map.phi_from_q(sol.dq),
        ddphi=angle_map.phi_from_q(sol.ddq),
        fk_residual=residual,
        sigma_min=sol.sigma_min,
        elbow=opts.elbow,
        within_limits=sol.within_limits,
        wall_time_s=time.perf_counter() - t0,
    )


def has_paper_structure(robot: Robot) -> bool:
    """Whether the robot is built as the paper's arm (three revolute joints in series on a fixed base), the
    structure whose wrist-point IK has closed-form branches (elbow up and down)."""
    from assc_verify.errors import StructureError

    try:
        robot.rigid_body.require_paper_structure()
    except StructureError:
        return False
    return True


def _sample_nearest_home(robot: Robot, path: Any, t: Array, t0: float) -> JointTrajectory:
    """The samples of a robot without the paper's structure: its Newton IK of one period of the path, nearest
    the home pose, held as a Fourier series (:func:`~assc_verify.kinematics.references.fourier_reference`, the
    reference its runs follow), evaluated at ``t`` with exact rates; FK residual by Pinocchio, the position
    Jacobian's smallest singular value by CasADi."""
    from assc_verify.kinematics.fk import CasadiKinematics
    from assc_verify.kinematics.references import fourier_reference

    ref = fourier_reference(robot, path)
    q, dq, ddq = ref.numpy(t)
    p, dp, ddp = path.evaluate(t)
    _, J = CasadiKinematics(robot.rigid_body, robot.tool_frame).jacobian(q)
    sigma = np.asarray(np.linalg.svd(J, compute_uv=False)[:, -1], dtype=float)
    lower, upper = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
    amap = robot.angle_map
    return JointTrajectory(
        t=t, p=p, dp=dp, ddp=ddp, q=q, dq=dq, ddq=ddq,
        phi=amap.phi_from_q(q), dphi=amap.phi_from_q(dq), ddphi=amap.phi_from_q(ddq),
        fk_residual=pinocchio_fk_residual(robot.rigid_body, q, p, robot.tool_frame),
        sigma_min=sigma,
        elbow="nearest home",
        within_limits=bool(np.all(q >= lower) and np.all(q <= upper)),
        wall_time_s=time.perf_counter() - t0,
    )  # fmt: skip


def pinocchio_fk_residual(model: RigidBodyModel, q: Array, p: Array, frame: str = "wrist") -> Array:
    """|FK(q) - p| per sample with Pinocchio's forward kinematics (independent of the CasADi FK), (N,) [m]."""
    m = model.model
    d = m.createData()
    fid = m.getFrameId(frame)
    pos = np.empty((q.shape[0], 3))
    for k in range(q.shape[0]):
        pin.forwardKinematics(m, d, q[k])
        pos[k] = pin.updateFramePlacement(m, d, fid).translation
    return np.linalg.norm(pos - p, axis=1)


def arm_points(model: RigidBodyModel, q: ArrayLike, frame: str = "wrist") -> Array:
    """Positions of the joint origins and the tool ``frame``, (N, joints + 1, 3) [m], for drawing the arm."""
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    m = model.model
    d = m.createData()
    fid = m.getFrameId(frame)
    out = np.empty((Q.shape[0], m.njoints, 3))
    for k in range(Q.shape[0]):
        pin.forwardKinematics(m, d, Q[k])
        for j in range(1, m.njoints):
            out[k, j - 1] = d.oMi[j].translation
        out[k, -1] = pin.updateFramePlacement(m, d, fid).translation
    return out
