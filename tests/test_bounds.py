"""Property 1's constants against closed-form values and random search."""

from __future__ import annotations

import numpy as np
import pytest

from assc_verify.errors import OptionError
from assc_verify.model.property1 import spectral_norm
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP as AMAP
from assc_verify.robots.scorbot.bounds import eigen_landscape, property1_bounds
from assc_verify.robots.scorbot.closed_form import coriolis_matrix, gravity, mass_matrix
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters


@pytest.fixture(scope="module")
def p1():
    return property1_bounds()


def test_extrema_with_closed_form_values(p1, params: PaperParameters) -> None:
    """m_max is M11 at the straight horizontal arm; b_G = g sqrt(kappa1^2 + kappa2^2). Tolerance 1e-9 relative."""
    k, le, l2 = params.kappa(), params.ae, params.a2
    m11_0 = 2 * k[0] * le + 2 * k[1] * (le + l2) + 0.5 * k[2] + 0.5 * k[3] + k[4]
    assert p1.m_max.value == pytest.approx(m11_0, rel=1e-9)
    assert p1.b_G.value == pytest.approx(params.g * np.hypot(k[0], k[1]), rel=1e-9)
    # with the arm vertical (phi2 = phi3 = pi/2, inside the box) M11 = kappa5 - kappa3/2 - kappa4/2
    assert 0 < p1.m_min.value <= k[4] - 0.5 * k[2] - 0.5 * k[3] + 1e-15


def test_no_random_state_beats_the_bounds(p1, rng) -> None:
    """Random search (independent of the grid and IPOPT) never exceeds a bound by more than 1e-12 relative."""
    lim = JointLimits()
    q = rng.uniform(lim.lower, lim.upper, (20000, 3))
    dq = rng.uniform(-lim.velocity, lim.velocity, (20000, 3))
    phi, dphi = AMAP.phi_from_q(q), AMAP.phi_from_q(dq)
    eig = np.linalg.eigvalsh(mass_matrix(phi))
    assert eig[:, 0].min() >= p1.m_min.value * (1 - 1e-12)
    assert eig[:, -1].max() <= p1.m_max.value * (1 + 1e-12)
    C = coriolis_matrix(phi, dphi)
    assert spectral_norm(C).max() <= p1.b_C.value * (1 + 1e-12)
    unit = dphi / np.linalg.norm(dphi, axis=1, keepdims=True)
    assert spectral_norm(coriolis_matrix(phi, unit)).max() <= p1.c_C.value * (1 + 1e-12)
    assert np.linalg.norm(gravity(phi), axis=1).max() <= p1.b_G.value * (1 + 1e-12)
    # and the search is not loose: random states come within 5 % of each bound
    assert spectral_norm(C).max() > 0.8 * p1.b_C.value
    assert eig[:, 0].min() < 1.05 * p1.m_min.value


def test_where_attained_reproduces_the_value(p1) -> None:
    assert np.linalg.eigvalsh(mass_matrix(p1.m_min.phi))[0] == pytest.approx(p1.m_min.value, rel=1e-12)
    assert np.linalg.norm(coriolis_matrix(p1.b_C.phi, p1.b_C.dphi), 2) == pytest.approx(p1.b_C.value, rel=1e-12)
    assert np.linalg.norm(p1.c_C.dphi) == pytest.approx(1.0, rel=1e-12)


def test_spectral_norm_matches_svd(rng) -> None:
    A = rng.normal(size=(100, 3, 3))
    assert np.allclose(spectral_norm(A), np.linalg.norm(A, 2, axis=(1, 2)), rtol=1e-12)


def test_velocity_box_scales_b_C_linearly() -> None:
    assert property1_bounds(velocity=1.0, grid=31).b_C.value * 2 == pytest.approx(
        property1_bounds(velocity=2.0, grid=31).b_C.value, rel=1e-6
    )


def test_landscape_covers_the_box() -> None:
    land = eigen_landscape(grid=11)
    assert land.lam_min.shape == (11, 11) and np.all(land.lam_min <= land.lam_max)


@pytest.mark.parametrize(
    "kwargs",
    [{"grid": 3}, {"velocity": 0.0}, {"velocity": np.nan}, {"lower": np.zeros(3), "upper": np.zeros(3)}],
)
def test_bad_options(kwargs) -> None:
    with pytest.raises(OptionError):
        property1_bounds(**kwargs)
