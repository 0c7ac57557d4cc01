"""Property 1's constants certified: m_min, m_max and b_G over a joint box as [found, certified] brackets.

For any robot with a CasADi dynamics model (eq. (18) on the paper's robot), over a box of URDF joint angles q
(phi = T q, the robot's angle map):

* **m_min, m_max**: the extreme eigenvalues of M over the box.  On each box of the branch and bound the entries
  of M are enclosed (:mod:`assc_verify.certify.interval`), giving a symmetric interval matrix with midpoint M_c
  and radius D.  Weyl's inequality bounds the eigenvalues of every matrix in it: lambda_min >= lambda_min(M_c)
  - ||D||_2 and lambda_max <= lambda_max(M_c) + ||D||_2, with ||D||_2 <= ||D||_F.  The eigenvalue of M_c
  itself is certified too: mu is a lower bound of lambda_min(M_c) when M_c - mu I has a Cholesky factor in
  arb arithmetic (every pivot's ball positive), and likewise for lambda_max;
* **b_G**: the largest ||G(phi)||_2, the branch and bound of :func:`~assc_verify.certify.bnb.maximise` on the
  scalar ||G||^2.

c_C (the Coriolis constant per unit rate) is not certified here: over the joint box and the unit sphere of rates
the interval bounds of ||C|| tried so far (Weyl on the interval matrix, or the scalar ||C u v||^2 over three
spheres) leave a gap of 20 % or more after tens of thousands of boxes.

Joints a function does not depend on (CasADi's structural dependency; eq. (18) has no phi1) are held at the
middle of their range, so that the search splits only the others.

``found`` is the best value at a point the search evaluated (eigenvalues by LAPACK in double precision), so
each bracket says: the constant is at least ``found`` in the direction that matters, and certainly no worse
than ``certified``.  A grid-and-optimiser value (the report's) must lie inside.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify.certify.bnb import BoundResult, branch_and_bound, maximise
from assc_verify.certify.interval import IntervalFunction
from assc_verify.errors import OptionError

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


@dataclass(frozen=True)
class CertifiedProperty1:
    """Property 1's constants over a joint box, each a bracket (:class:`~assc_verify.certify.bnb.BoundResult`:
    ``found`` at a point, ``certified`` bound ``bound``).

    Attributes:
        m_min: the smallest eigenvalue of M [kg m^2] (``bound`` <= every eigenvalue over the box).
        m_max: the largest eigenvalue of M [kg m^2] (``bound`` >= every eigenvalue).
        b_G: the largest ||G|| [N m] (``bound`` >= ||G|| everywhere).
        q_lower, q_upper: the joint box [rad].
        wall_time_s: [s].
    """

    m_min: BoundResult
    m_max: BoundResult
    b_G: BoundResult
    q_lower: list[float]
    q_upper: list[float]
    wall_time_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "m_min": self.m_min.to_dict(),
            "m_max": self.m_max.to_dict(),
            "b_G": self.b_G.to_dict(),
            "q_lower": self.q_lower,
            "q_upper": self.q_upper,
            "wall_time_s": self.wall_time_s,
        }


def _functions(robot: Any) -> tuple[ca.Function, ca.Function]:
    """M(q) (entries, column-major) and ||G(q)||^2 as SX functions of the URDF joint angles."""
    model, n = robot.dynamics, robot.n
    q = ca.SX.sym("q", n)
    phi = ca.mtimes(ca.DM(robot.angle_map.T), q)
    theta = ca.DM(np.asarray(model.nominal, dtype=float))
    M, _, G, _ = model.casadi_terms(phi, ca.SX.zeros(n), theta)
    return ca.Function("M", [q], [ca.vec(M)]), ca.Function("G2", [q], [ca.sumsqr(G)])


def held(f: ca.Function, lo: Array, hi: Array) -> tuple[Array, Array]:
    """The box with every input entry ``f`` does not depend on held at the middle of its range."""
    x = ca.SX.sym("x", f.nnz_in(0))
    y = f(x)
    lo, hi = lo.copy(), hi.copy()
    for i in range(lo.size):
        if not ca.depends_on(y, x[i]):
            lo[i] = hi[i] = 0.5 * (lo[i] + hi[i])
    return lo, hi


def certify_property1(
    robot: Any,
    q_lower: Any,
    q_upper: Any,
    *,
    rtol: float = 0.01,
    max_boxes: int = 20_000,
    progress: bool = False,
) -> CertifiedProperty1:
    """m_min, m_max and b_G of ``robot``'s dynamics model over the joint box, bracketed to ``rtol``.

    Args:
        robot: a :class:`~assc_verify.robot.Robot` with a CasADi dynamics model (its nominal parameters are used).
        q_lower, q_upper: the box of URDF joint angles [rad], one bound per joint.
        rtol: the relative gap at which each search stops (default 1 %).
        max_boxes: the box budget of each search.
        progress: progress bars on stderr.

    Raises:
        OptionError: a box of the wrong size, not finite, or empty.
    """
    n = robot.n
    lo = np.atleast_1d(np.asarray(q_lower, dtype=float))
    hi = np.atleast_1d(np.asarray(q_upper, dtype=float))
    if lo.shape != (n,) or hi.shape != (n,) or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
        raise OptionError("joint box", (q_lower, q_upper), f"needs {n} finite lower and upper bounds")
    if np.any(hi < lo):
        raise OptionError("joint box", (q_lower, q_upper), "needs lower <= upper on every joint")
    t0 = time.perf_counter()
    f_M, f_G2 = _functions(robot)
    F = IntervalFunction(f_M)
    lo_M, hi_M = held(f_M, lo, hi)

    def matrix(x: Array) -> Array:
        return np.asarray(f_M(x)).reshape(n, n, order="F")

    def weyl(a: Array, b: Array) -> tuple[Array, float]:
        """(M_c, a certified upper bound of ||D||_2) of the interval matrix enclosing M over the box."""
        e = F.enclose([(a, b)])
        lo_m, hi_m = e.lower[0].reshape(n, n, order="F"), e.upper[0].reshape(n, n, order="F")
        lo_m, hi_m = np.maximum(lo_m, lo_m.T), np.minimum(hi_m, hi_m.T)  # M is symmetric: both enclose one entry
        Mc = 0.5 * (lo_m + hi_m)
        D = np.maximum(hi_m - Mc, Mc - lo_m)
        if not np.all(np.isfinite(D)):
            return Mc, math.inf
        return Mc, float(np.sqrt(np.sum(D * D))) * (1 + 8 * np.finfo(float).eps) + 1e-300

    def low_bound(a: Array, b: Array) -> float:
        Mc, r = weyl(a, b)
        return certified_lambda_min(Mc) - r if math.isfinite(r) else -math.inf

    def high_bound(a: Array, b: Array) -> float:
        Mc, r = weyl(a, b)
        return certified_lambda_max(Mc) + r if math.isfinite(r) else math.inf

    m_min = branch_and_bound(
        low_bound, lambda x: float(np.linalg.eigvalsh(matrix(x))[0]), lo_M, hi_M, rtol=rtol, max_boxes=max_boxes,
        progress=progress, sense="min", label="m_min",
    )  # fmt: skip
    m_max = branch_and_bound(
        high_bound, lambda x: float(np.linalg.eigvalsh(matrix(x))[-1]), lo_M, hi_M, rtol=rtol, max_boxes=max_boxes,
        progress=progress, sense="max", label="m_max",
    )  # fmt: skip
    g2 = maximise(f_G2, *held(f_G2, lo, hi), rtol=rtol, max_boxes=max_boxes, progress=progress)
    # ||G|| from ||G||^2: the square root of the found value, and of the bound rounded up once more
    found, bound = math.sqrt(max(g2.found, 0.0)), math.sqrt(max(g2.bound, 0.0)) * (1 + 4 * np.finfo(float).eps)
    b_G = dataclasses.replace(g2, found=found, bound=bound, gap=abs(bound - found) / max(bound, 1e-300))
    return CertifiedProperty1(m_min, m_max, b_G, lo.tolist(), hi.tolist(), time.perf_counter() - t0)
