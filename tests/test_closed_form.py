"""The paper's closed form, eq. (18): shapes, errors, and independent derivations."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from assc_verify.errors import ShapeError
from assc_verify.robots.scorbot.closed_form import (
    SymbolicPaperModel,
    coriolis_matrix,
    friction,
    gravity,
    mass_matrix,
)
from assc_verify.robots.scorbot.params import PaperParameters

angle = st.floats(-np.pi, np.pi, allow_nan=False)
rate = st.floats(-5.0, 5.0, allow_nan=False)
vec3 = st.tuples(angle, angle, angle).map(np.array)
rate3 = st.tuples(rate, rate, rate).map(np.array)


_SYM = SymbolicPaperModel()


@pytest.fixture(scope="module")
def sym() -> SymbolicPaperModel:
    return _SYM


def test_shapes_follow_the_input(params: PaperParameters) -> None:
    assert mass_matrix(np.zeros(3), params).shape == (3, 3)
    assert mass_matrix(np.zeros((5, 3)), params).shape == (5, 3, 3)
    assert coriolis_matrix(np.zeros((1, 3)), np.ones((1, 3)), params).shape == (1, 3, 3)
    assert gravity(np.zeros(3), params).shape == (3,)
    assert friction(np.zeros((4, 3)), params).shape == (4, 3)


@pytest.mark.parametrize(
    ("phi", "dphi"),
    [(np.zeros(2), None), (np.zeros((3, 2)), None), (np.zeros((2, 3, 3)), None), (np.zeros(3), np.zeros(4))],
)
def test_bad_shapes_raise(phi: np.ndarray, dphi: np.ndarray | None) -> None:
    with pytest.raises(ShapeError):
        if dphi is None:
            mass_matrix(phi)
        else:
            coriolis_matrix(phi, dphi)


def test_non_finite_input_names_the_entry() -> None:
    with pytest.raises(ShapeError, match="nan"):
        gravity(np.array([0.0, np.nan, 0.0]))


def test_hand_evaluated_configurations(params: PaperParameters) -> None:
    """Eq. (18) evaluated by hand at two poses (arm horizontal; upper arm vertical)."""
    k, le, l2, g = params.kappa(), params.ae, params.a2, params.g
    M0 = mass_matrix(np.zeros(3), params)
    assert M0[0, 0] == pytest.approx(2 * k[0] * le + 2 * k[1] * (le + l2) + 0.5 * k[2] + 0.5 * k[3] + k[4], rel=1e-14)
    assert M0[1, 2] == pytest.approx(l2 * k[1], rel=1e-14)
    Mv = mass_matrix(np.array([0.3, np.pi / 2, 0.0]), params)
    assert Mv[0, 0] == pytest.approx(2 * k[1] * le - 0.5 * k[2] + 0.5 * k[3] + k[4], rel=1e-12)
    assert Mv[1, 2] == pytest.approx(0.0, abs=1e-18)
    assert gravity(np.zeros(3), params) == pytest.approx([0.0, k[0] * g, k[1] * g], rel=1e-14)
    assert friction(np.array([1.0, -2.0, 0.0]), params) == pytest.approx([k[7] + k[10], -2 * k[8] - k[11], 0.0])


def test_numpy_and_casadi_evaluators_agree(sym: SymbolicPaperModel, params: PaperParameters, rng) -> None:
    """The same printed formulas through two evaluators (checks the batch layout of .map). Tolerance 1e-15 abs."""
    phi, dphi = rng.uniform(-3, 3, (7, 3)), rng.uniform(-3, 3, (7, 3))
    assert np.abs(sym.batch("M", phi, None, params) - mass_matrix(phi, params)).max() < 1e-15
    assert np.abs(sym.batch("C", phi, dphi, params) - coriolis_matrix(phi, dphi, params)).max() < 1e-15
    assert np.abs(sym.batch("G", phi, None, params) - gravity(phi, params)).max() < 1e-15
    assert np.abs(sym.batch("F", phi, dphi, params) - friction(dphi, params)).max() < 1e-15


def test_the_fast_engines_angles_are_the_printed_ones_to_rounding(params: PaperParameters, rng) -> None:
    """Two ways to the ten cosines and sines of eq. (18): each by its own call (as printed) against the
    double-angle and difference formulas from the sines and cosines of phi2 and phi3 (the fast engine's);
    then M, C, G of both.  Tolerance 2e-15 for the numbers in [-1, 1] (the printed phi3 - phi2 of angles
    up to 2 pi is itself rounded by up to 9e-16), 2e-15 relative for M, C, G."""
    from assc_verify.robots.scorbot.closed_form import angle_values, identity_angles, printed_angles

    p2, p3 = rng.uniform(-2 * np.pi, 2 * np.pi, (2, 2000))
    printed = np.array(angle_values(printed_angles, p2, p3, np.cos, np.sin))
    derived = np.array(angle_values(identity_angles, p2, p3, np.cos, np.sin))
    assert np.abs(printed - derived).max() < 2e-15
    assert np.array_equal(printed[:4], derived[:4])
    fast = SymbolicPaperModel(identity_angles)
    phi, dphi = rng.uniform(-3, 3, (50, 3)), rng.uniform(-3, 3, (50, 3))
    for name in ("M", "C", "G"):
        want = _SYM.batch(name, phi, dphi, params)
        got = fast.batch(name, phi, dphi, params)
        assert np.abs(got - want).max() <= 2e-15 * np.abs(want).max()


def test_a_wrong_identity_is_caught(params: PaperParameters, rng) -> None:
    """The check above objects to a formula that is wrong (cos 2x = 2 cos^2 x, a sign dropped)."""
    from assc_verify.robots.scorbot.closed_form import angle_values, identity_angles, printed_angles

    def wrong(p2, p3, cos, sin):  # noqa: ANN001, ANN202
        v = list(identity_angles(p2, p3, cos, sin))
        v[4] = lambda: 2 * cos(p2) * cos(p2)
        return tuple(v)

    p2, p3 = rng.uniform(-3, 3, (2, 100))
    printed = np.array(angle_values(printed_angles, p2, p3, np.cos, np.sin))
    assert np.abs(printed - np.array(angle_values(wrong, p2, p3, np.cos, np.sin))).max() > 0.5
    fast, bad = SymbolicPaperModel(identity_angles), SymbolicPaperModel(wrong)
    phi = rng.uniform(-3, 3, (20, 3))
    good = np.abs(fast.batch("M", phi, None, params) - _SYM.batch("M", phi, None, params)).max()
    assert good < 1e-15 < np.abs(bad.batch("M", phi, None, params) - _SYM.batch("M", phi, None, params)).max()


def _christoffel_fd(phi: np.ndarray, dphi: np.ndarray, params: PaperParameters, h: float = 1e-6) -> np.ndarray:
    """Christoffel C from central finite differences of M (independent of CasADi)."""
    dM = np.empty((3, 3, 3))  # dM[i, j, k] = dM_ij / dphi_k
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        dM[:, :, k] = (mass_matrix(phi + e, params) - mass_matrix(phi - e, params)) / (2 * h)
    C = np.zeros((3, 3))
    for kk in range(3):
        for j in range(3):
            C[kk, j] = sum(0.5 * (dM[kk, j, i] + dM[kk, i, j] - dM[i, j, kk]) * dphi[i] for i in range(3))
    return C


@given(vec3, rate3)
def test_printed_C_is_the_christoffel_matrix_by_finite_differences(phi: np.ndarray, dphi: np.ndarray) -> None:
    """Printed C vs Christoffel symbols of M by finite differences; tolerance 1e-9 (FD error ~1e-11)."""
    params = PaperParameters()
    assert np.abs(coriolis_matrix(phi, dphi, params) - _christoffel_fd(phi, dphi, params)).max() < 1e-9


def test_printed_equation_is_euler_lagrange_of_its_energy(
    sym: SymbolicPaperModel, params: PaperParameters, rng
) -> None:
    """M ddphi + C dphi + G against d/dt dL/d(dphi) - dL/dphi of L = dphi^T M dphi / 2 - V by CasADi AD.

    V = g (kappa1 sin phi2 + kappa2 sin phi3) is the potential whose gradient is the printed G.
    Tolerance 1e-14 absolute (torques are ~1e-2 N m; both routes are exact up to rounding).
    """
    phi, dphi, ddphi = sym.phi, sym.dphi, ca.SX.sym("ddphi", 3)
    P = dict(zip(PaperParameters.field_names(), [sym.p[i] for i in range(sym.p.shape[0])], strict=True))
    V = P["g"] * (P["kappa1"] * ca.sin(phi[1]) + P["kappa2"] * ca.sin(phi[2]))
    L = 0.5 * ca.mtimes([dphi.T, sym.M, dphi]) - V
    dL_ddphi = ca.gradient(L, dphi)
    ddt = ca.jtimes(dL_ddphi, phi, dphi) + ca.jtimes(dL_ddphi, dphi, ddphi)
    el = ca.Function("el", [phi, dphi, ddphi, sym.p], [ddt - ca.gradient(L, phi)])
    for _ in range(20):
        x, v, a = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3), rng.uniform(-10, 10, 3)
        lhs = mass_matrix(x, params) @ a + coriolis_matrix(x, v, params) @ v + gravity(x, params)
        assert np.abs(np.asarray(el(x, v, a, params.as_vector())).ravel() - lhs).max() < 1e-14


@given(vec3)
def test_mass_matrix_symmetric_positive_definite(phi: np.ndarray) -> None:
    M = mass_matrix(phi, PaperParameters())
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M)[0] > 0.0


@given(vec3, rate3)
def test_alternative_factorisation_gives_the_same_vector(phi: np.ndarray, dphi: np.ndarray) -> None:
    """C_alt dphi == C dphi, tolerance 1e-15 absolute (C dphi is at most ~0.1 N m)."""
    params = PaperParameters()
    sym = _SYM
    C = coriolis_matrix(phi, dphi, params)
    C_alt = sym.batch("alternative_C", phi[None], dphi[None], params)[0]
    assert np.abs(C_alt @ dphi - C @ dphi).max() < 1e-15


def test_alternative_factorisation_breaks_property2(sym: SymbolicPaperModel, params: PaperParameters, rng) -> None:
    phi, dphi = rng.uniform(-3, 3, (50, 3)), rng.uniform(-2, 2, (50, 3))
    N = sym.batch("dMdt", phi, dphi, params) - 2 * sym.batch("alternative_C", phi, dphi, params)
    assert np.abs(N + np.swapaxes(N, 1, 2)).max() > 1e-3


@pytest.mark.parametrize(
    ("phi", "dphi"),
    [(0.5, None), (np.ones((2, 4)), None), (np.ones(3), np.ones((2, 3))), (np.ones((2, 3)), np.ones(3)),
     (np.ones((2, 3)), np.ones((3, 3)))],
    ids=["scalar", "four joints", "one phi, two dphi", "two phi, one dphi", "two phi, three dphi"],
)  # fmt: skip
def test_inputs_of_the_wrong_shape_are_refused(phi, dphi) -> None:
    from assc_verify.errors import ShapeError
    from assc_verify.robots.scorbot.closed_form import coriolis_matrix, mass_matrix

    with pytest.raises(ShapeError):
        mass_matrix(phi) if dphi is None else coriolis_matrix(phi, dphi)


def test_the_first_non_finite_entry_is_named() -> None:
    from assc_verify.errors import ShapeError
    from assc_verify.robots.scorbot.closed_form import mass_matrix

    phi = np.zeros((3, 3))
    phi[1, 2], phi[2, 0] = np.nan, np.inf
    with pytest.raises(ShapeError, match=r"entry \(1, 2\) is nan"):
        mass_matrix(phi)
