"""Any robot's dynamics model as the cross-check's closed form (assc_verify.model.dynamics_form), which asks the
paper's model claims of the robot in hand."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from assc_verify.claims import model as model_claims
from assc_verify.claims.rules import ClaimRules
from assc_verify.errors import UserModelError
from assc_verify.model.crosscheck import crosscheck
from assc_verify.model.dynamics_form import DynamicsClosedForm
from assc_verify.robot import load_robot
from assc_verify.robots.scorbot.eq18_check import Eq18Model
from assc_verify.robots.scorbot.robot import scorbot

ROOT = Path(__file__).resolve().parents[1]


def test_on_the_papers_robot_it_is_eq18_and_its_derivatives() -> None:
    """Two computations of eq. (18)'s terms and exact derivatives: CasADi's AD of the robot's dynamics model
    (PaperDynamics, the compiled engine's sine-cosine form) and Eq18Model (the printed closed form and its
    symbolic model); they agree to 1e-12 of each term's scale at 50 random states."""
    form, eq18 = DynamicsClosedForm(scorbot()), Eq18Model()
    rng = np.random.default_rng(3)
    phi, dphi = rng.uniform(-2.0, 2.0, (50, 3)), rng.uniform(-1.5, 1.5, (50, 3))
    pairs = [
        (form.terms(phi, dphi)[k], eq18.terms(phi, dphi)[k]) for k in range(4)
    ] + [
        (form.mass_matrix_dot(phi, dphi), eq18.mass_matrix_dot(phi, dphi)),
        (form.christoffel(phi, dphi), eq18.christoffel(phi, dphi)),
        (form.gravity_jacobian(phi), eq18.gravity_jacobian(phi)),
    ]  # fmt: skip
    for a, b in pairs:
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(np.abs(b).max(), 1e-300))


def test_another_robots_own_model_is_asked_the_papers_model_claims() -> None:
    arm = load_robot(ROOT / "urdf" / "two_link_planar.urdf")
    ev = model_claims.evidence(None, arm, samples=300, seed=1)
    assert not model_claims.is_eq18(ev) and ev.crosscheck.extra["model"] == arm.dynamics.name
    got = {k: j.verdict for k, j in model_claims.PART.judge_all(ev, ClaimRules()).items()}
    assert got.pop("model.property1_C") == "refuted"  # C is linear in dphi: no one b_C for every rate
    assert set(got.values()) == {"confirmed"} and len(got) == 7


def test_a_wrong_coriolis_matrix_is_caught_by_the_crosscheck_and_the_christoffel_claim() -> None:
    arm = load_robot(ROOT / "urdf" / "two_link_planar.urdf")

    class WrongC:
        """The arm's own model with 0.1 diag(dphi) added to C: not its rigid body's, not Christoffel's."""

        def __init__(self, inner):  # type: ignore[no-untyped-def]
            self.inner = inner
            self.name, self.n, self.nominal = "a wrong C", inner.n, inner.nominal

        def casadi_terms(self, x, dx, theta):  # type: ignore[no-untyped-def]
            M, C, G, F = self.inner.casadi_terms(x, dx, theta)
            return M, C + 0.1 * ca.diag(dx), G, F

    wrong = dataclasses.replace(arm, dynamics=WrongC(arm.dynamics))
    cc = crosscheck(arm.rigid_body, DynamicsClosedForm(wrong), samples=200, seed=0)
    assert not cc.agree and "C" in cc.disagreeing and not cc.christoffel_paper.holds
    assert cc.christoffel_urdf.holds  # Pinocchio's own C still is


def test_a_model_of_another_joint_count_is_refused_naming_it() -> None:
    arm = load_robot(ROOT / "urdf" / "two_link_planar.urdf")
    with pytest.raises(UserModelError, match="has 2 coordinates"):
        crosscheck(scorbot().rigid_body, DynamicsClosedForm(arm), samples=10)
