"""The trajectory claims of Sec. 3: eq. (19) read as a circle, and its inverse kinematics.

:func:`measure` samples eq. (19) at 100 Hz over 50 s, solves the IK with CasADi on both elbow branches, and
compares it with the closed-form IK of the paper's robot; :func:`evidence` is what the two claims read (a
:class:`TrajectoryEvidence`).  Each claim is declared below with its rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from assc_verify.claims.core import CONFIRMED, NOT_CHECKABLE, REFUTED, ClaimSpec, Judgement, Part
from assc_verify.claims.rules import ClaimRules


@dataclass(frozen=True)
class TrajectoryEvidence:
    """What the trajectory claims read.

    Attributes:
        elbow: the branch the references use (``up``).
        n_samples: samples of the reference.
        max_fk_residual: max |FK(q) - P_d| over the samples (Pinocchio FK) [m].
        min_singular_value: the smallest singular value of the position Jacobian along the path [m/rad].
        phi_min, phi_max: the references' range per joint [rad].
        within_limits: whether every sample lies inside the joint limits.
        peak_speed: the circle's largest speed [m/s].
        other_phi2: the other branch's range of phi2 [rad] where it is feasible, else None.
        other_error: why the other branch fails, else None.
    """

    elbow: str
    n_samples: int
    max_fk_residual: float
    min_singular_value: float
    phi_min: tuple[float, ...]
    phi_max: tuple[float, ...]
    within_limits: bool
    peak_speed: float
    other_phi2: tuple[float, float] | None
    other_error: str | None


@dataclass(frozen=True)
class TrajectoryStudy:
    """What :func:`measure` measured: the Evidence, the sampled reference, and for the report the closed-form
    IK's agreement and the paper's initial error.

    Attributes:
        closed_form_errors: max abs difference of q [rad], dq [rad/s], ddq [rad/s^2] between the CasADi IK
            with exact rates and the closed-form IK with central differences (h = 1e-4 s); None on a robot
            without a closed-form IK.
        initial_error: phi_d(0) - phi(0) with the runs' phi(0) [rad] (the paper's on the paper's robot).
        arm_points: the arm's joint positions at four instants of the reference [m]
            (:func:`assc_verify.trajectory.arm_points`).
    """

    evidence: TrajectoryEvidence
    trajectory: Any
    closed_form_errors: tuple[float, float, float] | None
    initial_error: tuple[float, ...]
    arm_points: Any = None
    task: Any = None
    """The path sampled: the robot's own task, else the paper's circle moved to its tool."""


def measure(inputs: Any = None, robot: Any = None, *, seed: int = 0) -> TrajectoryStudy:
    """Sample the robot's task (eq. (19) on the paper's robot; default the paper's robot) at 100 Hz over 50 s and
    solve its IK: on an arm of the paper's structure on both elbow branches, compared with the closed-form IK
    where the robot has one (:attr:`~assc_verify.robot.Robot.reference`); on another arm the IK nearest its home
    pose (:func:`assc_verify.trajectory.sample_trajectory`).

    ``inputs`` must be None: the trajectory reads no assumed value.
    """
    from assc_verify.errors import KinematicsError, OptionError
    from assc_verify.kinematics.references import default_path
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.simulation.compiled_engine import initial_angles
    from assc_verify.simulation.scenario import Scenario
    from assc_verify.trajectory import arm_points, has_paper_structure, sample_trajectory

    if inputs is not None:
        raise OptionError("inputs", inputs, "the trajectory's claims read no assumed value")
    robot = scorbot() if robot is None else robot
    traj = sample_trajectory(duration=50.0, rate=100.0, elbow="up", robot=robot)
    other_phi2, other_error = None, None
    if has_paper_structure(robot):
        try:
            down = sample_trajectory(duration=50.0, rate=100.0, elbow="down", robot=robot)
            other_phi2 = (float(down.phi[:, 1].min()), float(down.phi[:, 1].max()))
        except KinematicsError as exc:
            other_error = str(exc)
    errors = _closed_form_errors(robot, traj) if robot.reference is not None else None
    e0 = traj.phi[0] - initial_angles(robot, Scenario(), traj.phi[0])  # where the runs start (Sec. 3.1)
    ev = from_trajectory(traj, other_phi2, other_error)
    k = np.linspace(0, traj.n_samples - 1, 5).astype(int)[:-1]
    points = arm_points(robot.rigid_body, traj.q[k], robot.tool_frame)
    return TrajectoryStudy(ev, traj, errors, tuple(float(x) for x in e0), points, default_path(robot))


def _closed_form_errors(robot: Any, traj: Any) -> tuple[float, float, float]:
    """Max abs differences of q, dq and ddq between the CasADi IK with exact rates and the paper's closed-form
    IK with central differences (h = 1e-4 s)."""
    from assc_verify.robots.scorbot.ik import ScorbotClosedFormIK

    ik = ScorbotClosedFormIK()
    closed = ik.solve(traj.p, "up")
    h = 1e-4
    qa = ik.solve(robot.task.evaluate(traj.t + h)[0], "up")
    qb = ik.solve(robot.task.evaluate(traj.t - h)[0], "up")
    return (
        float(np.abs(closed - traj.q).max()),
        float(np.abs((qa - qb) / (2 * h) - traj.dq).max()),
        float(np.abs((qa - 2 * closed + qb) / h**2 - traj.ddq).max()),
    )


def from_trajectory(
    traj: Any, other_phi2: tuple[float, float] | None = None, other_error: str | None = None
) -> TrajectoryEvidence:
    """The Evidence of a sampled reference (:func:`assc_verify.trajectory.sample_trajectory`), with what the
    other branch gave."""
    s = traj.summary()
    return TrajectoryEvidence(
        elbow=traj.elbow,
        n_samples=s["n_samples"],
        max_fk_residual=s["max_fk_residual"],
        min_singular_value=s["min_singular_value"],
        phi_min=tuple(s["phi_min"]),
        phi_max=tuple(s["phi_max"]),
        within_limits=bool(s["within_limits"]),
        peak_speed=float(np.linalg.norm(traj.dp, axis=1).max()),
        other_phi2=other_phi2,
        other_error=other_error,
    )


def evidence(inputs: Any = None, robot: Any = None, *, seed: int = 0) -> TrajectoryEvidence:
    """What the trajectory claims read (:func:`measure`'s Evidence)."""
    return measure(inputs, robot, seed=seed).evidence


def _eq19(ev: TrajectoryEvidence, rules: ClaimRules) -> Judgement:
    """A reading of the text, not a computation: eq. (19) as printed has no time variable, so what it claims
    cannot be checked as printed; the row records the reading the library uses instead."""
    return Judgement(NOT_CHECKABLE)


def _ik(ev: TrajectoryEvidence, rules: ClaimRules) -> Judgement:
    """The circle is reachable inside the joint limits on the branch used, to 1e-9 m."""
    return Judgement(CONFIRMED if ev.within_limits and ev.max_fk_residual < 1e-9 else REFUTED)


CLAIMS = (
    ClaimSpec(
        "trajectory.eq19_time",
        "P_d = [0.36 + 0.05 sin(0.04 pi), 0.05 cos(0.04 pi), 0.4]^T",
        "Sec. 3, eq. (19)",
        (),
        _eq19,
        "workspace",
    ),
    ClaimSpec(
        "trajectory.ik",
        "The position trajectories of the joints are obtained by the inverse kinematic equation.",
        "Sec. 3",
        (),
        _ik,
        "references",
    ),
)

PART = Part(
    "trajectory",
    "the reference trajectory, eq. (19), and its inverse kinematics",
    CLAIMS,
    evidence,
    sweepable=False,
    cost="eq. (19) sampled and solved on both branches, about 1 s",
)
