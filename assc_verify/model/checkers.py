"""The checkers of a cross-check, each a function of sampled arrays: term agreement, skew-symmetry of
dM/dt - 2C, the Christoffel test, whether G is a gradient (curl and loop integrals) and of which potential,
and the symmetry and definiteness of M.  Each is fed wrong input in tests/test_crosscheck.py and
tests/test_crosscheck_units.py and must object.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import OptionError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.pinocchio_model import RigidBodyModel

Array = NDArray[np.float64]

TERMS = ("M", "C", "Cv", "G", "F", "dMdt", "tau")


@dataclass(frozen=True)
class Tolerance:
    """Agreement thresholds.

    Attributes:
        rtol: relative to the term's scale (its largest magnitude over the samples).
        atol: absolute floor, for terms whose scale is zero.
        fd_rtol: for exact derivatives against central finite differences,
            whose truncation and rounding errors are ~ 1e-10 relative here.
        fd_step: finite-difference step along the velocity direction [s].
    """

    rtol: float = 1e-9
    atol: float = 1e-14
    fd_rtol: float = 1e-6
    fd_step: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("rtol", "atol", "fd_rtol", "fd_step"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise OptionError(name, value, "must be finite and > 0")

    def bound(self, scale: float) -> float:
        """The largest error accepted for a term of this scale."""
        return self.atol + self.rtol * scale


@dataclass(frozen=True)
class TermComparison:
    """How one term compares between the two models.

    Attributes:
        name: term name (see :data:`TERMS`).
        max_abs_err: largest absolute entry-wise error over the samples.
        max_rel_err: ``max_abs_err / scale``.
        scale: largest magnitude of the term over the samples (paper side).
        worst_sample: index of the sample with the largest error.
        worst_phi: that sample's paper angles [rad].
        worst_dphi: that sample's paper rates [rad/s].
        agree: within tolerance.
    """

    name: str
    max_abs_err: float
    max_rel_err: float
    scale: float
    worst_sample: int
    worst_phi: list[float]
    worst_dphi: list[float]
    agree: bool


@dataclass(frozen=True)
class SkewCheck:
    """Skew-symmetry of N = dM/dt - 2C (Property 2) for one model.

    Attributes:
        max_abs: largest |N + N^T| entry over the samples.
        max_quadratic: largest |x^T N x| over the samples, x a random unit vector.
        scale: largest |dM/dt| entry (what max_abs is compared with).
        fd_max_err: largest |dM/dt exact - dM/dt central difference|.
        fd_agrees: exact and finite-difference dM/dt agree within fd_rtol.
        holds: max_abs within tolerance of scale.
    """

    max_abs: float
    max_quadratic: float
    scale: float
    fd_max_err: float
    fd_agrees: bool
    holds: bool


@dataclass(frozen=True)
class ChristoffelCheck:
    """Whether a model's C is the Christoffel-symbol Coriolis matrix of its own M.

    Many matrices give the same C dq; the Christoffel one is the one built from
    the partial derivatives of M (c_ijk = (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)/2).
    """

    max_abs_diff: float
    scale: float
    holds: bool


@dataclass(frozen=True)
class GravityCheck:
    """Whether the paper's G is the gradient of a potential.

    Attributes:
        curl_max: largest |dG/dphi - (dG/dphi)^T| (exact Jacobian, CasADi).
        loop_integral_max: largest |closed-loop integral of G . dphi| over
            random triangles in the joint box (Gauss-Legendre quadrature).
        potential_max_err: largest |integral of G_q . dq - (V(q_b) - V(q_a))|
            over random segments, V the URDF's potential energy (Pinocchio).
        scale: typical size of the integrals (||G|| max times the box diameter).
        is_gradient: curl and loop integrals vanish within tolerance.
        matches_urdf_potential: the paper's G is the gradient of the URDF's V.
    """

    curl_max: float
    loop_integral_max: float
    potential_max_err: float
    scale: float
    is_gradient: bool
    matches_urdf_potential: bool


def sample_errors(paper: Array, urdf: Array) -> Array:
    """Largest absolute entry-wise difference per sample, (N,)."""
    n = paper.shape[0]
    return np.abs(paper - urdf).reshape(n, -1).max(axis=1)


def compare_term(name: str, paper: Array, urdf: Array, phi: Array, dphi: Array, tol: Tolerance) -> TermComparison:
    """Compare one term sample by sample.

    Args:
        name: term name.
        paper: (N, ...) paper side, already in joint coordinates.
        urdf: (N, ...) URDF side, same shape.
        phi, dphi: (N, 3) the samples in paper angles, for reporting.
        tol: thresholds.
    """
    if paper.shape != urdf.shape:
        raise ValueError(f"term {name}: shapes {paper.shape} and {urdf.shape} differ")
    err = sample_errors(paper, urdf)
    scale = float(np.abs(paper).max()) if paper.size else 0.0
    k = int(np.argmax(err))
    max_abs = float(err[k])
    return TermComparison(
        name=name,
        max_abs_err=max_abs,
        max_rel_err=max_abs / scale if scale > 0 else float("inf") if max_abs > 0 else 0.0,
        scale=scale,
        worst_sample=k,
        worst_phi=phi[k].tolist(),
        worst_dphi=dphi[k].tolist(),
        agree=bool(max_abs <= tol.bound(scale)),
    )


def skew_check(Mdot: Array, C: Array, Mdot_fd: Array, tol: Tolerance, rng: np.random.Generator) -> SkewCheck:
    """Property 2 for one model from its dM/dt and C at N samples.

    Args:
        Mdot: (N, n, n) exact dM/dt.
        C: (N, n, n) Coriolis matrix.
        Mdot_fd: (N, n, n) dM/dt by central finite differences.
        tol: thresholds.
        rng: for the random test vectors x.
    """
    N = Mdot - 2.0 * C
    S = N + np.swapaxes(N, 1, 2)
    x = rng.standard_normal(Mdot.shape[:2])
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    quad = np.einsum("ni,nij,nj->n", x, N, x)
    scale = float(np.abs(Mdot).max())
    fd = float(np.abs(Mdot - Mdot_fd).max())
    max_abs = float(np.abs(S).max())
    return SkewCheck(
        max_abs=max_abs,
        max_quadratic=float(np.abs(quad).max()),
        scale=scale,
        fd_max_err=fd,
        fd_agrees=bool(fd <= tol.atol + tol.fd_rtol * scale),
        holds=bool(max_abs <= tol.bound(scale)),
    )


def christoffel_from_jacobian(D: Array, dq: Array) -> Array:
    """Christoffel-symbol Coriolis matrix from D[n, i, j, k] = dM_ij/dq_k.

    C_kj = sum_i (D[k, j, i] + D[k, i, j] - D[i, j, k]) dq_i / 2.
    """
    return 0.5 * (
        np.einsum("nkji,ni->nkj", D, dq) + np.einsum("nkij,ni->nkj", D, dq) - np.einsum("nijk,ni->nkj", D, dq)
    )


def christoffel_check(C: Array, C_christoffel: Array, tol: Tolerance) -> ChristoffelCheck:
    """Compare a Coriolis matrix with the Christoffel one, (N, n, n) each."""
    diff = float(np.abs(C - C_christoffel).max())
    scale = float(np.abs(C_christoffel).max())
    return ChristoffelCheck(max_abs_diff=diff, scale=scale, holds=bool(diff <= tol.bound(scale)))


_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)


def line_integrals(Gfun: Any, a: Array, b: Array) -> Array:
    """Integral of G(x) . dx along the segments a -> b, (N, n) each, by 24-point Gauss-Legendre."""
    s = 0.5 * (_GL_NODES + 1.0)
    w = 0.5 * _GL_WEIGHTS
    n, d = a.shape
    pts = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]  # (N, K, n)
    Gv = Gfun(pts.reshape(-1, d)).reshape(n, s.size, d)
    return np.einsum("nkd,nd,k->n", Gv, b - a, w)


def gravity_check(
    G_phi: Callable[[Array], Array],
    dG_dphi: Callable[[Array], Array],
    urdf: RigidBodyModel,
    amap: AngleMap,
    q_lo: Array,
    q_hi: Array,
    rng: np.random.Generator,
    tol: Tolerance,
    n_paths: int = 64,
) -> GravityCheck:
    """Is a gravity vector a gradient, and is it the gradient of the URDF's potential?

    Args:
        G_phi: gravity as a function of phi, (N, n) -> (N, n) [N m].
        dG_dphi: its Jacobian, (N, n) -> (N, n, n) (the curl test; the loop integrals use G alone).
        urdf, amap: the URDF model and phi = T q.
        q_lo, q_hi: joint box to draw paths in [rad].
        rng: random generator for the paths.
        tol: thresholds.
        n_paths: number of random triangles and segments.
    """
    G_fun, J_fun = G_phi, dG_dphi
    qa, qb, qc = (rng.uniform(q_lo, q_hi, (n_paths, q_lo.size)) for _ in range(3))
    pa, pb, pc = (amap.phi_from_q(x) for x in (qa, qb, qc))
    J = J_fun(pa)
    curl = float(np.abs(J - np.swapaxes(J, 1, 2)).max())
    loop = line_integrals(G_fun, pa, pb) + line_integrals(G_fun, pb, pc) + line_integrals(G_fun, pc, pa)

    def G_q(x: Array) -> Array:
        return amap.tau_q_from_phi(G_fun(amap.phi_from_q(x)))

    work = line_integrals(G_q, qa, qb)
    dV = urdf.potential_energy(qb) - urdf.potential_energy(qa)
    Gmax = float(np.abs(G_fun(pa)).max())
    diameter = float(np.linalg.norm(q_hi - q_lo))
    scale = Gmax * diameter
    curl_ok = curl <= tol.bound(float(np.abs(J).max()))
    loop_max = float(np.abs(loop).max())
    pot_err = float(np.abs(work - dV).max())
    return GravityCheck(
        curl_max=curl,
        loop_integral_max=loop_max,
        potential_max_err=pot_err,
        scale=scale,
        is_gradient=bool(curl_ok and loop_max <= tol.bound(scale)),
        matches_urdf_potential=bool(pot_err <= tol.bound(scale)),
    )


def inertia_properties(M: Array) -> tuple[float, float]:
    """Largest asymmetry max |M - M^T| and smallest eigenvalue of the symmetric part, over (N, n, n)."""
    asym = float(np.abs(M - np.swapaxes(M, 1, 2)).max())
    min_eig = float(np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, 1, 2)))[:, 0].min())
    return asym, min_eig
