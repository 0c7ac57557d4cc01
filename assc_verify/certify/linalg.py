"""Certified eigenvalue and singular-value bounds of double-precision matrices, by Cholesky factors in arb
arithmetic (python-flint): a shifted matrix that has a factor with every pivot's ball positive is positive
definite, whatever LAPACK's own rounding; and of symmetric interval matrices, preconditioned by the midpoint's
eigenvectors (:func:`preconditioned_eigen_bounds`)."""

from __future__ import annotations

import math

import numpy as np
from flint import arb, arb_mat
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


def _down(x: arb) -> float:
    """A double at or below every point of the ball x."""
    return math.nextafter(float(x.lower()), -math.inf)


def _up(x: arb) -> float:
    """A double at or above every point of the ball x."""
    return math.nextafter(float(x.upper()), math.inf)


def _frobenius(A: arb_mat, rows: list[int], cols: list[int]) -> arb:
    """An upper bound (an exact arb point) of the Frobenius norm of every matrix in the ball matrix A's block
    (rows, cols); infinite where a ball is."""
    top = _up(sum((A[i, j] * A[i, j] for i in rows for j in cols), arb(0)))
    if not math.isfinite(top):
        return arb("inf")
    return arb(_up(arb(max(top, 0.0)).sqrt()))


def _block_bounds(B: arb_mat, R: arb_mat, blocks: list[list[int]]) -> tuple[arb, arb]:
    """The block Gershgorin bounds (Feingold and Varga) of every symmetric matrix within R of B's midpoints, B's
    indices split into ``blocks``: each eigenvalue lies within sum over l != k of ||B_kl||_2 of the spectrum of
    some diagonal block B_kk, whose spectrum lies within ||R_kk||_2 of its midpoint block's, itself within the
    Gershgorin discs of that block; 2-norms bounded by Frobenius norms.  (lower, upper) as arb balls."""
    low: arb | None = None
    high: arb | None = None
    for k, rows in enumerate(blocks):
        couple = sum((_frobenius(B, rows, cols) + _frobenius(R, rows, cols)
                      for m, cols in enumerate(blocks) if m != k), arb(0))  # fmt: skip
        own = _frobenius(R, rows, rows)
        for i in rows:
            disc = sum((abs(B[i, j]) for j in rows if j != i), arb(0))
            lo, hi = B[i, i] - disc - own - couple, B[i, i] + disc + own + couple
            low = lo if low is None else (lo if _down(lo) < _down(low) else low)
            high = hi if high is None else (hi if _up(hi) > _up(high) else high)
    assert low is not None and high is not None
    return low, high


def _paired_bounds(B: arb_mat, R: arb_mat) -> tuple[arb, arb]:
    """Bounds of the spectrum of every symmetric matrix within R of B's midpoints, second order in the coupling.

    For a symmetric A = [[A11, A12], [A12^T, A22]] with lambda_min(A11) >= l1, lambda_min(A22) >= l2 and
    ||A12||_2 <= beta, every x = (x1, x2) has x^T A x >= l1 |x1|^2 + l2 |x2|^2 - 2 beta |x1| |x2|, so that
    lambda_min(A) >= lambda_min([[l1, -beta], [-beta, l2]]) = (l1 + l2) / 2 - sqrt(((l1 - l2) / 2)^2 + beta^2)
    (and lambda_max(A) <= (u1 + u2) / 2 + sqrt(((u1 - u2) / 2)^2 + beta^2) for upper bounds u1, u2).  Where the
    blocks' spectra are apart this charges them beta^2 / |l2 - l1|, not beta: the wrist's small eigenvalue of a
    six-joint arm is then charged the square of its coupling to the shoulder.  Applied recursively over the
    contiguous ranges of B's indices (in the order of Mc's eigenvalues), each range's bound the best of its
    Gershgorin bound (the discs of its midpoint block widened by ||R_kk||_2) and of every split into two; norms
    bounded by Frobenius norms.  (lower, upper) of the whole as arb balls."""
    n = B.nrows()
    memo: dict[tuple[int, int], tuple[arb, arb]] = {}

    def magnitude(x: arb) -> arb:  # an exact point at or above |every point of x|
        return arb(max(abs(_down(x)), abs(_up(x))))

    def span(i: int, j: int) -> tuple[arb, arb]:
        if (i, j) not in memo:
            idx = list(range(i, j))
            low, high = _block_bounds(B, R, [idx])
            for k in range(i + 1, j):
                (l1, u1), (l2, u2) = span(i, k), span(k, j)
                beta = _frobenius(B, idx[: k - i], idx[k - i :]) + _frobenius(R, idx[: k - i], idx[k - i :])
                hl, hu = magnitude((l1 - l2) / 2), magnitude((u1 - u2) / 2)
                lo, hi = (l1 + l2) / 2 - (hl * hl + beta * beta).sqrt(), (u1 + u2) / 2 + (hu * hu + beta * beta).sqrt()
                low = lo if _down(lo) > _down(low) else low
                high = hi if _up(hi) < _up(high) else high
            memo[(i, j)] = (low, high)
        return memo[(i, j)]

    return span(0, n)


def preconditioned_eigen_bounds(Mc: Array, D: Array) -> tuple[float, float]:
    """Certified (a lower bound of the smallest, an upper bound of the largest) eigenvalue of every symmetric
    matrix M with |M - Mc| <= D entry by entry, the interval matrix first turned into Mc's eigenbasis.

    Weyl's bound, lambda(Mc) -+ ||D||_2, charges every eigenvalue with the radius of the whole matrix: on a
    six-joint arm the wrist's eigenvalue (0.0158 kg m^2 on the UR5) drowns in the shoulder's radius.  Here X is
    Mc's matrix of eigenvectors (LAPACK's, so only nearly orthogonal) and B = X^T M X, congruent to M, is
    enclosed as B_c = X^T Mc X, nearly diagonal, with radius R = |X|^T D |X| (|X^T (M - Mc) X| <= |X|^T D |X|
    entry by entry): row i of R is the radius the i-th eigenvector sees.  B's eigenvalues are bounded by the
    block Gershgorin theorem of Feingold and Varga over a split of the eigenvectors, in the order of their
    eigenvalues, into a first and a last group (each split tried, and with every eigenvector apart, and with all
    in one block, which is Weyl's bound in the eigenbasis; the best of them is kept): the small eigenvalues are
    then charged with their own radius and the coupling to the others, not with the large ones' radius.  Back to
    M by the congruence: x^T M x = y^T B y with y = X^-1 x and sigma_min(X)^2 |y|^2 <= |x|^2 <=
    sigma_max(X)^2 |y|^2, X's singular values bounded by Gershgorin's discs of X^T X; so lambda_min(M) >= mu /
    sigma_max(X)^2 for a lower bound mu >= 0 of lambda_min(B) (mu / sigma_min(X)^2 for mu < 0), and likewise
    for the largest.  Every product and sum is done on arb balls (python-flint), so the bounds hold whatever the
    rounding.  This is the preconditioning of interval eigenvalue bounds by the midpoint's eigenvectors (Hladik,
    Daney and Tsigaridas, 2010; Rump's verified eigenvalue enclosures in INTLAB work the same way).

    Returns (-inf, inf) where D or Mc is not finite, D has a negative entry, or X^T X is not shown positive
    definite.
    """
    Mc, D = np.asarray(Mc, dtype=float), np.asarray(D, dtype=float)
    n = Mc.shape[0]
    if n == 0 or not (np.all(np.isfinite(Mc)) and np.all(np.isfinite(D))) or np.any(D < 0):
        return -math.inf, math.inf
    _, X = np.linalg.eigh(Mc)
    Xa, absX = arb_mat(X.tolist()), arb_mat(np.abs(X).tolist())
    B = Xa.transpose() * arb_mat(Mc.tolist()) * Xa
    R = absX.transpose() * arb_mat(D.tolist()) * absX
    G = Xa.transpose() * Xa
    order = list(range(n))
    # all in one block is the first bound _paired_bounds tries for the whole range, so it is not repeated here
    splits = [[[i] for i in order]] + [[order[:k], order[k:]] for k in range(1, n)]
    low, high = -math.inf, math.inf
    for lo, hi in [_block_bounds(B, R, blocks) for blocks in splits] + [_paired_bounds(B, R)]:
        if math.isfinite(_down(lo)) and math.isfinite(_up(hi)):  # a NaN or infinite ball bounds nothing
            low, high = max(low, _down(lo)), min(high, _up(hi))
    if not (math.isfinite(low) and math.isfinite(high)):
        return -math.inf, math.inf
    s_low, s_high = _block_bounds(G, arb_mat(n, n), [[i] for i in order])  # Gershgorin's discs of X^T X
    s_lo, s_hi = _down(s_low), _up(s_high)
    if not (s_lo > 0 and math.isfinite(s_hi)):
        return -math.inf, math.inf
    lam_low = arb(low) / arb(s_hi) if low >= 0 else arb(low) / arb(s_lo)
    lam_high = arb(high) / arb(s_lo) if high >= 0 else arb(high) / arb(s_hi)
    return _down(lam_low), _up(lam_high)
