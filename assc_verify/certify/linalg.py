"""Certified eigenvalue and singular-value bounds of double-precision matrices, by Cholesky factors in arb
arithmetic (python-flint): a shifted matrix that has a factor with every pivot's ball positive is positive
definite, whatever LAPACK's own rounding."""

from __future__ import annotations

import math

import numpy as np
from flint import arb
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _positive_definite(A: Array) -> bool:
    """True only if the symmetric matrix A (exact doubles) is positive definite: its Cholesky factor exists in
    arb arithmetic, every pivot's ball strictly positive."""
    n = A.shape[0]
    L = [[arb(0)] * n for _ in range(n)]
    for j in range(n):
        d = arb(float(A[j, j])) - sum((L[j][k] * L[j][k] for k in range(j)), arb(0))
        if not d > 0:
            return False
        L[j][j] = d.sqrt()
        for i in range(j + 1, n):
            s = arb(float(A[i, j])) - sum((L[i][k] * L[j][k] for k in range(j)), arb(0))
            L[i][j] = s / L[j][j]
    return True


def certified_lambda_min(A: Array) -> float:
    """A certified lower bound of the smallest eigenvalue of the symmetric double matrix A."""
    lam = float(np.linalg.eigvalsh(A)[0])
    margin = 16 * np.finfo(float).eps * max(float(np.abs(A).max()), 1e-300) * A.shape[0]
    for _ in range(60):
        mu = lam - margin
        if _positive_definite(A - mu * np.eye(A.shape[0])):
            # A - mu I was formed in doubles: each diagonal entry rounded by at most half an ulp
            return mu - 2 * np.finfo(float).eps * (abs(mu) + float(np.abs(np.diag(A)).max()))
        margin *= 4
    return -math.inf


def certified_lambda_max(A: Array) -> float:
    """A certified upper bound of the largest eigenvalue of the symmetric double matrix A."""
    return -certified_lambda_min(-A)


def certified_sigma_max(A: Array) -> float:
    """A certified upper bound of the largest singular value of the double matrix A: the largest eigenvalue of the
    symmetric embedding [[0, A], [A^T, 0]], whose eigenvalues are +-sigma_i(A) (its entries are A's, exactly)."""
    m, n = A.shape
    S = np.zeros((m + n, m + n))
    S[:m, m:] = A
    S[m:, :m] = A.T
    return certified_lambda_max(S)
