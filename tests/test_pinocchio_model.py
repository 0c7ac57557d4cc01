"""The Pinocchio wrapper: each algorithm against an independent route."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from assc_verify.errors import ShapeError
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.urdf import load_scorbot
from assc_verify.testing import joint_states

_MODEL = load_scorbot()
_STATES = joint_states(_MODEL, rate=2.0)  # the pytest plugin's strategy: q inside the joint limits, |dq_i| <= 2
q_st = _STATES.map(lambda s: s[0])
v_st = _STATES.map(lambda s: s[1])


def test_batch_and_single_shapes(scorbot: RigidBodyModel) -> None:
    assert scorbot.mass_matrix(np.zeros(3)).shape == (3, 3)
    assert scorbot.mass_matrix(np.zeros((4, 3))).shape == (4, 3, 3)
    assert scorbot.mass_matrix_jacobian(np.zeros((2, 3))).shape == (2, 3, 3, 3)
    with pytest.raises(ShapeError):
        scorbot.gravity(np.zeros(6))


@given(q_st)
def test_mass_matrix_jacobian_against_finite_differences(q: np.ndarray) -> None:
    """dM/dq from RNEA derivatives vs central differences of crba; tolerance 1e-9 abs (M ~ 1e-2)."""
    D = _MODEL.mass_matrix_jacobian(q)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (_MODEL.mass_matrix(q + e) - _MODEL.mass_matrix(q - e)) / (2 * h)
        assert np.abs(D[:, :, k] - fd).max() < 1e-9


@given(q_st, v_st, v_st)
def test_rnea_is_M_ddq_plus_C_dq_plus_G(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> None:
    """RNEA against crba, computeCoriolisMatrix and gravity assembled by hand; 1e-14 abs."""
    m = _MODEL
    lhs = m.rnea(q, dq, ddq)
    rhs = m.mass_matrix(q) @ ddq + m.coriolis_matrix(q, dq) @ dq + m.gravity(q)
    assert np.abs(lhs - rhs).max() < 1e-14
    assert np.abs(m.coriolis_vector(q, dq) - m.coriolis_matrix(q, dq) @ dq).max() < 1e-15


@given(q_st)
def test_gravity_is_gradient_of_potential(q: np.ndarray) -> None:
    """computeGeneralizedGravity vs central differences of computePotentialEnergy; 1e-8 abs."""
    h = 1e-6
    fd = np.array(
        [(_MODEL.potential_energy(q + h * e) - _MODEL.potential_energy(q - h * e)) / (2 * h) for e in np.eye(3)]
    )
    assert np.abs(_MODEL.gravity(q) - fd).max() < 1e-8


def test_friction_acts_on_absolute_rates(scorbot: RigidBodyModel) -> None:
    """Moving only the elbow (dq3) turns the forearm absolutely: friction on joint 3 and none on joint 2."""
    tau = scorbot.friction_torque(np.array([0.0, 0.0, 1.0]), SCORBOT_ANGLE_MAP)
    assert tau == pytest.approx([0.0, 0.52 + 0.018, 0.52 + 0.018])
    # shoulder alone moves both absolute angles phi2 and phi3 together
    tau = scorbot.friction_torque(np.array([0.0, 1.0, -1.0]), SCORBOT_ANGLE_MAP)
    assert tau == pytest.approx([0.0, 0.52 + 0.018, 0.0])


def test_wrapper_does_not_share_the_model(scorbot: RigidBodyModel) -> None:
    m = scorbot.model
    m.gravity.linear = np.zeros(3)
    assert scorbot.gravity(np.zeros(3))[1] != 0.0
