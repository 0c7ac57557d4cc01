"""Certified eigenvalue bounds of symmetric interval matrices, preconditioned by the midpoint's eigenvectors
(assc_verify.certify.linalg.preconditioned_eigen_bounds)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from assc_verify.certify.linalg import preconditioned_eigen_bounds


def _members(Mc: np.ndarray, D: np.ndarray, rng: np.random.Generator, k: int) -> np.ndarray:
    """k symmetric matrices of the interval matrix [Mc - D, Mc + D]: half at random inside, half at vertices."""
    n = Mc.shape[0]
    U = rng.uniform(-1.0, 1.0, size=(k, n, n))
    U[: k // 2] = np.sign(U[: k // 2])  # vertices, where the extreme eigenvalues of an interval matrix sit
    U = np.triu(U) + np.transpose(np.triu(U, 1), (0, 2, 1))
    return Mc + U * D


def test_every_member_of_random_interval_matrices_has_its_eigenvalues_inside_the_bounds() -> None:
    """Two computations: the certified bounds of 300 random symmetric interval matrices (1 to 7 rows, radii from
    1e-7 to 0.3 of the entries, graded eigenvalues as an arm's inertia has them) against LAPACK's eigenvalues of
    100,000 of their members, vertices included; a member may pass a bound by LAPACK's own error only (1e-12 of
    the matrix's size)."""
    rng = np.random.default_rng(7)
    members = 0
    for _ in range(300):
        n = int(rng.integers(1, 8))
        Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        Mc = Q @ np.diag(10.0 ** rng.uniform(-2.5, 1.0, size=n)) @ Q.T
        D = np.abs(Mc) * 10.0 ** rng.uniform(-7, -0.5) + 10.0 ** rng.uniform(-9, -3)
        D = 0.5 * (D + D.T)
        low, high = preconditioned_eigen_bounds(Mc, D)
        ev = np.linalg.eigvalsh(_members(Mc, D, rng, 334))
        slack = 1e-12 * np.abs(Mc).max()
        assert ev[:, 0].min() >= low - slack and ev[:, -1].max() <= high + slack
        members += ev.shape[0]
    assert members >= 100_000


def test_the_bound_is_exact_for_diagonal_intervals_and_beats_weyl_on_a_graded_matrix() -> None:
    """Against exact answers: for a diagonal midpoint with radii on the diagonal only, the extreme eigenvalues
    are min(c_i - d_i) and max(c_i + d_i), which the bounds meet to 1e-12.  On an arm-like matrix (a shoulder
    block of eigenvalues 1 to 5 with radius 0.05 per entry, a wrist block of 0.0158 to 0.05 with 1e-4, coupled
    by 1e-3) Weyl's bound (lambda_min - ||D||_F) is below zero, and the preconditioned one proves the matrix
    positive definite; against the smallest eigenvalue of 100,000 of its vertices (LAPACK), it is below that
    by under 0.1 % (the first-order block bound, the coupling charged whole, gave 0.0125: 20 % below)."""
    c, d = np.array([3.0, 0.2, 1.5]), np.array([0.1, 0.05, 0.3])
    low, high = preconditioned_eigen_bounds(np.diag(c), np.diag(d))
    assert low <= min(c - d) <= low + 1e-12 and high - 1e-12 <= max(c + d) <= high
    Mc = np.diag([5.0, 3.0, 1.0, 0.05, 0.02, 0.0158])
    D = np.zeros((6, 6))
    D[:3, :3], D[3:, 3:], D[:3, 3:], D[3:, :3] = 0.05, 1e-4, 1e-3, 1e-3
    weyl = 0.0158 - math.sqrt(float(np.sum(D * D)))
    low, _ = preconditioned_eigen_bounds(Mc, D)
    sampled = float(np.linalg.eigvalsh(_members(Mc, D, np.random.default_rng(3), 200_000))[:, 0].min())
    assert weyl < 0 < low <= sampled and (sampled - low) / sampled < 1e-3


def test_the_charge_of_a_coupling_between_separated_eigenvalues_is_second_order() -> None:
    """Two computations: the certified bounds of diag(1, 2) with its off-diagonal entries in [-eps, eps] against
    the exact extreme eigenvalues of that interval matrix, 3/2 -+ sqrt(1/4 + eps^2) (at its vertices): they agree
    to 1e-12 for eps from 1e-2 to 1e-4, so the bound's deficit falls with eps^2 (a quarter per halving; the
    first-order block bound charged eps whole)."""
    deficits = []
    for eps in (1e-2, 5e-3, 2.5e-3, 1e-4):
        low, high = preconditioned_eigen_bounds(np.diag([1.0, 2.0]), np.array([[0.0, eps], [eps, 0.0]]))
        exact = math.sqrt(0.25 + eps * eps)
        assert low <= 1.5 - exact <= low + 1e-12 and high - 1e-12 <= 1.5 + exact <= high
        deficits.append(1.0 - low)
    assert deficits[1] / deficits[0] == pytest.approx(0.25, rel=1e-3)
    assert deficits[2] / deficits[1] == pytest.approx(0.25, rel=1e-3)


@pytest.mark.parametrize(
    "Mc, D",
    [
        (np.eye(2), np.array([[0.1, -0.1], [-0.1, 0.1]])),  # a negative radius
        (np.eye(2), np.full((2, 2), np.nan)),
        (np.array([[1.0, np.inf], [np.inf, 1.0]]), np.zeros((2, 2))),
    ],
    ids=["negative radius", "NaN radius", "infinite midpoint"],
)
def test_a_radius_or_midpoint_that_bounds_nothing_gives_no_bound(Mc: np.ndarray, D: np.ndarray) -> None:
    assert preconditioned_eigen_bounds(Mc, D) == (-math.inf, math.inf)


def test_the_member_check_objects_to_a_bound_that_forgets_the_coupling(monkeypatch) -> None:
    """The soundness check above fed a wrong bound (the blocks' coupling and own radii taken as zero, as a bound
    that forgot them would): some member's eigenvalue falls outside it."""
    from flint import arb

    from assc_verify.certify import linalg

    monkeypatch.setattr(linalg, "_frobenius", lambda *_a: arb(0))
    rng = np.random.default_rng(7)
    escaped = False
    for _ in range(50):
        n = int(rng.integers(2, 6))
        Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        Mc = Q @ np.diag(10.0 ** rng.uniform(-2.5, 1.0, size=n)) @ Q.T
        D = 0.5 * (np.abs(Mc) + np.abs(Mc).T) * 0.1
        low, high = preconditioned_eigen_bounds(Mc, D)
        ev = np.linalg.eigvalsh(_members(Mc, D, rng, 200))
        escaped |= bool(ev[:, 0].min() < low or ev[:, -1].max() > high)
    assert escaped
