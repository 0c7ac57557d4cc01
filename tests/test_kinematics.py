"""Forward and inverse kinematics: three FKs that must agree, IK round trips, exact rates, bad paths."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from hypothesis import given
from hypothesis import strategies as st

from assc_verify.errors import JointLimitError, SingularityError, StructureError, UnreachableError
from assc_verify.kinematics import CasadiKinematics, IKOptions, PathIK
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.model.urdf_io import example_robot_data_dir
from assc_verify.robots.scorbot.ik import ScorbotClosedFormIK
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.robots.scorbot.urdf import default_urdf_path, load_scorbot
from assc_verify.testing import joint_states
from assc_verify.trajectory import CallablePath, LinePath, sample_trajectory

_MODEL = load_scorbot()
_KIN = CasadiKinematics(_MODEL)
_IK = {e: PathIK(_MODEL, options=IKOptions(elbow=e), reach=ScorbotClosedFormIK()) for e in ("up", "down")}
_CLOSED = ScorbotClosedFormIK()
q_st = joint_states(_MODEL).map(lambda s: s[0])  # the pytest plugin's strategy: inside the joint limits


def _pinocchio_fk(model: RigidBodyModel, q: np.ndarray, frame: str) -> np.ndarray:
    m = model.model
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    return d.oMf[m.getFrameId(frame)].translation.copy()


_YOURDF = yourdfpy.URDF.load(str(default_urdf_path()), build_scene_graph=True, load_meshes=False)


@given(q_st)
def test_casadi_pinocchio_yourdfpy_fk_agree(q: np.ndarray) -> None:
    """Three FKs of the wrist point (CasADi from Pinocchio's placements, Pinocchio, yourdfpy): 1e-15 m.

    yourdfpy (through trimesh's scene graph) leaves a joint transform unchanged for an angle below a
    tolerance (measured from the zero pose: 3.2e-9 rad for joints 2 and 3, 1.2e-8 rad for joint 1;
    q = (0, 0, 4.3e-9) rad was once found 9.5e-10 m off), so against yourdfpy the bound is 1e-15 m
    plus 2e-8 rad (the three joints' tolerances, rounded up) times the arm's 0.47 m reach.
    """
    p_ca = _KIN.position(q)
    p_pin = _pinocchio_fk(_MODEL, q, "wrist")
    _YOURDF.update_cfg(dict(zip(_YOURDF.actuated_joint_names, q, strict=True)))
    p_yd = _YOURDF.get_transform("wrist", "base_link")[:3, 3]
    assert np.abs(p_ca - p_pin).max() < 1e-15
    assert np.abs(p_ca - p_yd).max() < 1e-15 + 2e-8 * 0.47


def test_fk_works_for_another_serial_chain() -> None:
    """CasADi FK built from UR5's Pinocchio model against Pinocchio's FK of its tool frame (1e-14 m)."""
    ur5 = RigidBodyModel.from_urdf(example_robot_data_dir() / "ur_description" / "urdf" / "ur5_robot.urdf")
    kin = CasadiKinematics(ur5, "tool0")
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(-3, 3, ur5.nq)
        assert np.abs(kin.position(q) - _pinocchio_fk(ur5, q, "tool0")).max() < 1e-14
    with pytest.raises(StructureError, match="3 joints"):
        kin.newton_step()
    with pytest.raises(StructureError, match="no frame"):
        CasadiKinematics(ur5, "nonexistent")


@given(q_st, st.sampled_from(["up", "down"]))
def test_ik_round_trip_over_the_workspace(q: np.ndarray, elbow: str) -> None:
    """FK(IK(p)) = p (1e-12 m) on the branch; a front-facing solution equals the closed form (1e-9 rad)."""
    sign = -1 if elbow == "up" else 1
    q = q.copy()
    q[2] = sign * max(abs(q[2]), 0.05)  # on the branch, away from the stretched arm
    p = _KIN.position(q)
    r = np.hypot(p[0], p[1])
    if r < 0.02:  # the wrist on the base axis is singular
        return
    sol = _IK[elbow].solve_point(p)
    assert np.abs(_KIN.position(sol) - p).max() < 1e-12
    assert np.sign(sol[2]) == sign
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    if abs(wrap(sol[0] - np.arctan2(p[1], p[0]))) < 1e-6:  # facing the point: the closed form's solution
        assert np.abs(wrap(sol - _CLOSED.solve(p, elbow))).max() < 1e-9


def test_path_ik_matches_closed_form_and_derivatives() -> None:
    """CasADi IK vs closed form (1e-13 rad); exact dq, ddq vs central differences of the closed form."""
    tr = sample_trajectory(duration=50.0, rate=20.0, robot=scorbot())
    assert np.abs(_CLOSED.solve(tr.p, "up") - tr.q).max() < 1e-13
    h = 1e-4
    from assc_verify.robots.scorbot.reference import paper_circle

    path = paper_circle()
    qa = _CLOSED.solve(path.evaluate(tr.t + h)[0], "up")
    qb = _CLOSED.solve(path.evaluate(tr.t - h)[0], "up")
    q0 = _CLOSED.solve(tr.p, "up")
    # central differences: truncation ~h^2 |q'''| ~ 1e-10, rounding ~1e-16/h ~ 1e-12
    assert np.abs((qa - qb) / (2 * h) - tr.dq).max() < 1e-9
    # second differences: rounding ~1e-16/h^2 ~ 1e-8 dominates
    assert np.abs((qa - 2 * q0 + qb) / h**2 - tr.ddq).max() < 1e-6


def test_line_path_rates_against_differences() -> None:
    """A minimum-jerk line: exact joint rates vs central differences of the joint positions (1e-6)."""
    line = LinePath(np.array([0.30, -0.05, 0.35]), np.array([0.38, 0.08, 0.45]), 4.0)
    tr = sample_trajectory(line, duration=4.0, rate=2000.0, robot=scorbot())
    dt = tr.t[1] - tr.t[0]
    fd = (tr.q[2:] - tr.q[:-2]) / (2 * dt)
    assert np.abs(fd - tr.dq[1:-1]).max() < 1e-6
    assert np.abs(tr.dq[0]).max() == 0.0 and np.abs(tr.dq[-1]).max() < 1e-12  # rests at both ends


def test_unreachable_point_names_time_and_reason() -> None:
    far = LinePath(np.array([0.36, 0.0, 0.4]), np.array([0.9, 0.0, 0.4]), 2.0)
    with pytest.raises(UnreachableError, match="exceeds the reach") as info:
        sample_trajectory(far, duration=2.0, rate=50.0, robot=scorbot())
    assert info.value.t is not None and 0 < info.value.t <= 2.0 and len(info.value.point) == 3
    with pytest.raises(UnreachableError):
        _CLOSED.solve(np.array([0.0, 0.0, 2.0]))


def test_path_to_the_stretched_arm_is_singular() -> None:
    """Ending exactly at full reach (a2 + a3 from the shoulder, arm straight) is a singularity."""
    full = np.array([0.025 + 0.444, 0.0, 0.35])
    line = LinePath(np.array([0.35, 0.0, 0.40]), full, 2.0)
    with pytest.raises(SingularityError, match="singular") as info:
        sample_trajectory(line, duration=2.0, rate=50.0, robot=scorbot())
    assert info.value.t == pytest.approx(2.0, abs=0.05)


def test_path_over_the_base_axis_is_singular() -> None:
    """The wrist crossing the yaw axis (x = y = 0): the base joint's column of J vanishes."""
    line = CallablePath(
        lambda t: (
            np.column_stack([0.05 - 0.05 * t, np.zeros_like(t), np.full_like(t, 0.6)]),
            np.column_stack([np.full_like(t, -0.05), np.zeros_like(t), np.zeros_like(t)]),
            np.zeros((t.size, 3)),
        )
    )
    with pytest.raises(SingularityError) as info:
        sample_trajectory(line, duration=2.0, rate=50.0, robot=scorbot())
    assert info.value.t == pytest.approx(1.0, abs=0.05)


def test_joint_limit_violation_names_the_joint() -> None:
    with pytest.raises(JointLimitError, match="shoulder") as info:
        sample_trajectory(duration=50.0, rate=10.0, elbow="down", robot=scorbot())
    assert info.value.t is not None
    tr = sample_trajectory(
        duration=50.0, rate=10.0, elbow="down", options=IKOptions(enforce_limits=False), robot=scorbot()
    )
    assert not tr.within_limits and tr.phi[:, 1].min() < np.radians(-35)
