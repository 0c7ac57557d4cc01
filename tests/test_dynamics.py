"""The robot/model seam: Robot values, the dynamics-model protocol and the CasADi rigid-body recursion.

The backbone here: the CasADi recursion (assc_verify.dynamics.rigid_body, one
implementation written over Pinocchio's model data) against Pinocchio's own
algorithms (crba, rnea, computeCoriolisMatrix, computeGeneralizedGravity,
aba) on the UR5, the Panda (arm joints, fingers locked), the Scorbot and
the two-link arm, at seeded random states; tolerance 1e-12 relative to each
term's largest entry (both are double-precision evaluations of a few hundred
operations, ~1e-15 apart in practice).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from assc_verify.dynamics import DynamicsModel
from assc_verify.errors import OptionError, StructureError
from assc_verify.robot import load_robot
from assc_verify.robots.scorbot import closed_form
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.robot import scorbot

from conftest import REPO

RTOL = 1e-12
ROBOTS = ["ur5", "panda", "scorbot", "two_link"]


def _robot(name: str):
    if name == "scorbot":
        from assc_verify.robots.scorbot.urdf import default_urdf_path

        return load_robot(default_urdf_path())
    if name == "two_link":
        return load_robot(REPO / "urdf" / "two_link_planar.urdf")
    return load_robot(name)


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return _robot(request.param)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def test_casadi_recursion_agrees_with_pinocchio(robot) -> None:
    """M, C, G, tau and ddq from the CasADi recursion against crba, computeCoriolisMatrix, gravity, rnea, aba."""
    m = robot.pinocchio_model
    d = m.createData()
    body = robot.dynamics.body
    terms = ca.Function("t", [body.q, body.dq, body.theta], [body.M, body.C, body.G])
    ddq_sym = ca.SX.sym("tau", body.n)
    fd = ca.Function(
        "fd", [body.q, body.dq, ddq_sym, body.theta], [body.forward_dynamics(body.q, body.dq, ddq_sym, body.theta)]
    )
    rng = np.random.default_rng(11)
    worst = {"M": 0.0, "C": 0.0, "G": 0.0, "tau": 0.0, "aba": 0.0}
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, body.n)
        dq = rng.uniform(-2, 2, body.n)
        ddq = rng.uniform(-5, 5, body.n)
        tau = rng.uniform(-5, 5, body.n)
        M, C, G = (np.array(x) for x in terms(q, dq, body.nominal))
        Mp = pin.crba(m, d, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        worst["M"] = max(worst["M"], _rel(M, Mp))
        worst["C"] = max(worst["C"], _rel(C, pin.computeCoriolisMatrix(m, d, q, dq)))
        worst["G"] = max(worst["G"], _rel(G.ravel(), pin.computeGeneralizedGravity(m, d, q)))
        worst["tau"] = max(worst["tau"], _rel(M @ ddq + C @ dq + G.ravel(), pin.rnea(m, d, q, dq, ddq)))
        worst["aba"] = max(
            worst["aba"], _rel(np.array(fd(q, dq, tau, body.nominal)).ravel(), pin.aba(m, d, q, dq, tau))
        )
    assert max(worst.values()) < RTOL, worst


def test_adam_robotics_agrees_on_the_ur5() -> None:
    """A third computation where it loads the robot: adam-robotics' CRBA and bias force on the UR5, 1e-12."""
    adam = pytest.importorskip(
        "adam.casadi", reason="adam-robotics comes with the test extra; without it this third check is left out"
    )
    robot = load_robot("ur5")
    kd = adam.KinDynComputations(robot.source, list(robot.joint_names), gravity=np.array([0, 0, -9.81, 0, 0, 0]))
    Mf, bf = kd.mass_matrix_fun(), kd.bias_force_fun()
    body = robot.dynamics.body
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq = rng.uniform(-3, 3, 6), rng.uniform(-2, 2, 6)
        M = np.array(Mf(np.eye(4), q))[6:, 6:]
        h = np.array(bf(np.eye(4), q, np.zeros(6), dq)).ravel()[6:]
        assert _rel(M, body.batch("M", q)[0]) < RTOL
        assert _rel(h, body.batch("Cv", q, dq)[0] + body.batch("G", q)[0]) < RTOL


def test_the_checker_objects_to_a_wrong_inertia() -> None:
    """Feed the comparison a model whose last body is 1 % heavier: M no longer agrees with crba."""
    robot = load_robot("ur5")
    body = robot.dynamics.body
    theta = body.nominal.copy()
    theta[-10] *= 1.01
    m = robot.pinocchio_model
    d = m.createData()
    q = np.full(6, 0.3)
    Mp = pin.crba(m, d, q)
    Mp = np.triu(Mp) + np.triu(Mp, 1).T
    assert _rel(body.batch("M", q, theta=theta)[0], Mp) > 1e-6


def test_skew_symmetry_by_construction(robot) -> None:
    """dM/dt - 2C is skew for the Christoffel C built from the recursion's M (1e-12 of |dM/dt|)."""
    body = robot.dynamics.body
    rng = np.random.default_rng(5)
    q, dq = rng.uniform(-3, 3, (10, body.n)), rng.uniform(-2, 2, (10, body.n))
    N = body.batch("dMdt", q, dq) - 2 * body.batch("C", q, dq)
    assert np.abs(N + np.swapaxes(N, 1, 2)).max() <= RTOL * np.abs(body.batch("dMdt", q, dq)).max()


def test_paper_dynamics_is_eq18_through_the_protocol() -> None:
    """PaperDynamics (NumPy and CasADi) against closed_form's functions at the paper's table, 1e-14."""
    p = PaperParameters()
    model = PaperDynamics(p)
    assert isinstance(model, DynamicsModel)
    rng = np.random.default_rng(2)
    x, dx = ca.SX.sym("x", 3), ca.SX.sym("dx", 3)
    f = ca.Function("f", [x, dx], list(model.casadi_terms(x, dx, ca.DM(model.nominal))))
    for _ in range(10):
        phi, dphi = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        ref = (
            closed_form.mass_matrix(phi, p),
            closed_form.coriolis_matrix(phi, dphi, p),
            closed_form.gravity(phi, p),
            closed_form.friction(dphi, p),
        )
        for a, b, c in zip(model.numpy_terms(phi, dphi), f(phi, dphi), ref, strict=True):
            np.testing.assert_allclose(a, c, rtol=1e-14, atol=1e-14)
            np.testing.assert_allclose(np.array(b).reshape(c.shape), c, rtol=1e-14, atol=1e-14)


def test_load_change_scales_the_inertial_parameters() -> None:
    """The paper's model scales kappa1..7 (the table rescaled here); the URDF model scales every body."""
    import dataclasses

    p = PaperParameters()
    by_hand = dataclasses.replace(p, **{f"kappa{i}": getattr(p, f"kappa{i}") * 2.0 for i in range(1, 8)})
    np.testing.assert_array_equal(PaperDynamics(p).loaded(p.as_vector(), 2.0), by_hand.as_vector())
    ur5 = load_robot("ur5").dynamics
    q = np.full(6, 0.4)
    M1 = ur5.numpy_terms(q, np.zeros(6)).M
    M2 = ur5.numpy_terms(q, np.zeros(6), ur5.loaded(ur5.nominal, 2.0)).M
    np.testing.assert_allclose(M2, 2.0 * M1, rtol=1e-13)


@pytest.mark.parametrize("name", ["ur5", "two_link", "paper"])
def test_batched_terms_equal_the_terms_state_by_state(name: str) -> None:
    """batch_terms at N states against numpy_terms at each (two evaluations of the same model, one batched,
    one state by state): bit for bit on eq. (18) and on a URDF's CasADi recursion, nominal and loaded theta."""
    model = PaperDynamics() if name == "paper" else _robot(name).dynamics
    rng = np.random.default_rng(4)
    x, dx = rng.uniform(-2, 2, (25, model.n)), rng.uniform(-2, 2, (25, model.n))
    for theta in (model.nominal, model.loaded(model.nominal, 1.7)):
        batched = model.batch_terms(x, dx, theta)
        for k in range(x.shape[0]):
            for a, b in zip(batched, model.numpy_terms(x[k], dx[k], theta), strict=True):
                np.testing.assert_array_equal(a[k], b)
    M, C, G, F = model.batch_terms(x, dx)
    assert M.shape == C.shape == (25, model.n, model.n) and G.shape == F.shape == (25, model.n)


def test_robot_values() -> None:
    """The Panda's fingers are locked (prismatic), the Scorbot carries eq. (18) and its angle map."""
    panda = load_robot("panda")
    assert panda.n == 7 and set(panda.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert any("locked at 0" in n for n in panda.notes)
    ur5 = load_robot("ur5")
    assert ur5.n == 6 and ur5.tool_frame == "tool0"
    assert ur5.tool_position(np.zeros(6)).shape == (3,)
    sb = scorbot()
    assert sb.n == 3 and isinstance(sb.dynamics, PaperDynamics) and sb.angle_map.T[2, 1] == 1.0


def test_locking_at_a_stated_configuration_moves_the_model() -> None:
    """Locking the UR5's wrist_3 at 1 rad instead of 0 leaves 5 joints; M changes only by the locked link's pose."""
    a = load_robot("ur5", locked={"wrist_3_joint": 0.0})
    b = load_robot("ur5", locked={"wrist_3_joint": 1.0})
    assert a.n == b.n == 5 and b.locked == {"wrist_3_joint": 1.0}
    q = np.full(5, 0.2)
    Ma, Mb = a.rigid_body.mass_matrix(q), b.rigid_body.mass_matrix(q)
    assert not np.allclose(Ma, Mb, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.dynamics.numpy_terms(q, np.zeros(5)).M, Mb, rtol=1e-12, atol=1e-14)


def test_robot_loader_refuses_bad_input(tmp_path) -> None:
    with pytest.raises(OptionError, match="unknown"):
        load_robot("no_such_robot")
    with pytest.raises(OptionError, match="no such joint"):
        load_robot("ur5", locked={"elbow": 0.0})
    with pytest.raises(OptionError, match="no such frame"):
        load_robot("ur5", tool_frame="nowhere")
    with pytest.raises(OptionError, match="no such URDF"):
        load_robot(tmp_path / "missing.urdf")
    with pytest.raises(StructureError, match="serial chain|revolute"):
        load_robot("talos_full_v2")


@pytest.mark.parametrize("axis", ["1 0 0", "0 1 0", "0 0.6 0.8", "0 0 -1"])
def test_every_kind_of_revolute_axis(axis: str, tmp_path) -> None:
    """The two-link arm with its joints about x, y, an unaligned axis and -z (JointModelRX, RY,
    RevoluteUnaligned): the recursion against crba, computeCoriolisMatrix and gravity (1e-12)."""
    text = (REPO / "urdf" / "two_link_planar.urdf").read_text().replace('<axis xyz="0 0 1"/>', f'<axis xyz="{axis}"/>')
    f = tmp_path / "arm.urdf"
    f.write_text(text)
    robot = load_robot(f)
    m = robot.pinocchio_model
    d = m.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, dq = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        M, C, G, _ = robot.dynamics.numpy_terms(q, dq)
        Mp = pin.crba(m, d, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert _rel(M, Mp) < RTOL
        assert _rel(C, pin.computeCoriolisMatrix(m, d, q, dq)) < RTOL
        assert np.abs(G - pin.computeGeneralizedGravity(m, d, q)).max() <= RTOL * max(np.abs(G).max(), 1.0)
