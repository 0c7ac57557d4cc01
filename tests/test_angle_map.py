"""The angle map phi = T q: inverses and invariance of power and kinetic energy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from assc_verify.errors import ParameterError
from assc_verify.model.angle_map import AngleMap
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.closed_form import mass_matrix

vec = st.tuples(*[st.floats(-10, 10, allow_nan=False)] * 3).map(np.array)


def test_scorbot_map_is_phi3_equals_q2_plus_q3() -> None:
    assert SCORBOT_ANGLE_MAP.phi_from_q([0.1, 0.2, 0.3]) == pytest.approx([0.1, 0.2, 0.5])
    assert SCORBOT_ANGLE_MAP.q_from_phi([0.1, 0.2, 0.5]) == pytest.approx([0.1, 0.2, 0.3])


@given(vec)
def test_inverse_round_trip(q: np.ndarray) -> None:
    m = SCORBOT_ANGLE_MAP
    assert np.abs(m.q_from_phi(m.phi_from_q(q)) - q).max() <= 1e-14 * (1 + np.abs(q).max())


@given(vec, vec)
def test_power_is_invariant(tau_phi: np.ndarray, dq: np.ndarray) -> None:
    """tau_q . dq == tau_phi . dphi (virtual work), relative tolerance 1e-12."""
    m = SCORBOT_ANGLE_MAP
    lhs = m.tau_q_from_phi(tau_phi) @ dq
    rhs = tau_phi @ m.phi_from_q(dq)
    assert lhs == pytest.approx(rhs, rel=1e-12, abs=1e-12)


@given(vec, vec)
def test_kinetic_energy_is_invariant(phi: np.ndarray, dq: np.ndarray) -> None:
    m = SCORBOT_ANGLE_MAP
    M_phi = mass_matrix(phi)
    dphi = m.phi_from_q(dq)
    assert dq @ m.matrix_q_from_phi(M_phi) @ dq == pytest.approx(dphi @ M_phi @ dphi, rel=1e-12, abs=1e-15)
    assert np.abs(m.matrix_phi_from_q(m.matrix_q_from_phi(M_phi)) - M_phi).max() < 1e-15


def test_batches_map_row_by_row(rng) -> None:
    q = rng.normal(size=(6, 3))
    m = SCORBOT_ANGLE_MAP
    assert np.allclose(m.phi_from_q(q), np.stack([m.T @ x for x in q]))
    A = rng.normal(size=(6, 3, 3))
    assert np.allclose(m.matrix_q_from_phi(A), np.stack([m.T.T @ a @ m.T for a in A]))


@pytest.mark.parametrize("T", [np.zeros((3, 3)), np.ones((2, 2)), np.full((3, 3), np.nan)])
def test_bad_maps_are_rejected(T: np.ndarray) -> None:
    with pytest.raises(ParameterError):
        AngleMap(T)


def test_a_custom_map_from_lists(rng) -> None:
    """A map given as nested lists (phi1 = q1 + q2, a coupled base) works like an array and has its own inverse."""
    m = AngleMap([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]])
    q = rng.normal(size=(5, 3))
    phi = m.phi_from_q(q)
    np.testing.assert_allclose(phi, np.stack([[a + b, b, 2 * c] for a, b, c in q]), rtol=1e-15)
    np.testing.assert_allclose(m.q_from_phi(phi), q, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(m.T_inv @ m.T, np.eye(3), atol=1e-15)


def test_torques_map_both_ways(rng) -> None:
    """tau_q = T^T tau_phi and tau_phi = T^-T tau_q written out, against the library (1e-15)."""
    m = SCORBOT_ANGLE_MAP
    tau_phi = rng.normal(size=(4, 3))
    tau_q = m.tau_q_from_phi(tau_phi)
    np.testing.assert_allclose(tau_q, tau_phi @ m.T, rtol=1e-15)
    np.testing.assert_allclose(tau_q[:, 1], tau_phi[:, 1] + tau_phi[:, 2], rtol=1e-15)  # shoulder feels the forearm
    np.testing.assert_allclose(m.tau_phi_from_q(tau_q), tau_phi, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("shape", [(3,), (2, 3), (4, 3, 3, 3), (3, 2)])
def test_matrix_maps_refuse_non_square_input(shape: tuple[int, ...]) -> None:
    from assc_verify.errors import ShapeError

    with pytest.raises(ShapeError):
        SCORBOT_ANGLE_MAP.matrix_q_from_phi(np.ones(shape))
    with pytest.raises(ShapeError):
        SCORBOT_ANGLE_MAP.matrix_phi_from_q(np.ones(shape))


@pytest.mark.parametrize("shape", [(2,), (4,), (2, 2, 3)])
def test_vector_maps_refuse_other_shapes(shape: tuple[int, ...]) -> None:
    from assc_verify.errors import ShapeError

    for f in (SCORBOT_ANGLE_MAP.phi_from_q, SCORBOT_ANGLE_MAP.q_from_phi, SCORBOT_ANGLE_MAP.tau_q_from_phi):
        with pytest.raises(ShapeError):
            f(np.ones(shape))


def test_a_singular_map_is_refused() -> None:
    with pytest.raises(ParameterError, match="invertible"):
        AngleMap([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])


@pytest.mark.parametrize("shape", [(4, 3), (5, 4, 3)])
def test_matrix_maps_refuse_non_square_stacks(shape: tuple[int, ...]) -> None:
    from assc_verify.errors import ShapeError

    with pytest.raises(ShapeError):
        SCORBOT_ANGLE_MAP.matrix_q_from_phi(np.ones(shape))


@pytest.mark.parametrize(
    "T", [np.eye(3)[:, :2], np.ones((2, 2, 2)), np.zeros((0, 0)), np.array([2.0]), 2.0, [[1, 2], [3]], "abc", object()]
)
def test_a_map_must_be_a_square_matrix_of_numbers(T) -> None:
    """Not square, not a matrix (3-D, 1-D, a scalar), empty, ragged, text or not a number: a ParameterError each."""
    with pytest.raises(ParameterError, match="square"):
        AngleMap(T)


@pytest.mark.parametrize("n", [2, 6, 7])
def test_a_map_of_n_coordinates_checks_its_own_size(n: int) -> None:
    """An n-by-n map takes (n,) vectors and (n, n) matrices and refuses the Scorbot's (3,)."""
    from assc_verify.errors import ShapeError

    T = np.eye(n) + np.diag(np.ones(n - 1), -1)
    amap = AngleMap(T)
    q = np.arange(1.0, n + 1)
    np.testing.assert_allclose(amap.q_from_phi(amap.phi_from_q(q)), q, rtol=0, atol=1e-12)
    A = np.diag(q)
    np.testing.assert_allclose(amap.matrix_phi_from_q(amap.matrix_q_from_phi(A)), A, rtol=0, atol=1e-12)
    assert AngleMap.identity(n).n == n
    with pytest.raises(ShapeError, match=rf"expected \(\.\.\., {n}\)"):
        amap.phi_from_q(np.zeros(3))


def test_a_map_is_immutable() -> None:
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        SCORBOT_ANGLE_MAP.T = np.eye(3)  # type: ignore[misc]


def test_a_one_by_one_map_is_a_map() -> None:
    """n = 1 is a robot with one joint: phi = 2 q."""
    amap = AngleMap([[2.0]])
    assert amap.n == 1
    np.testing.assert_allclose(amap.phi_from_q([0.5]), [1.0])
    np.testing.assert_allclose(amap.tau_q_from_phi([1.0]), [2.0])
