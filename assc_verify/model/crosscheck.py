"""Cross-check of the paper's closed form (eq. 18) against a URDF model in Pinocchio.

Two independent computations of each term must agree:

======  =====================================  ===========================================
term    paper side (absolute angles, mapped)   URDF side (Pinocchio, joint angles q)
======  =====================================  ===========================================
M       T^T M(phi) T                           crba
C       T^T C(phi, dphi) T                     computeCoriolisMatrix
Cv      T^T C(phi, dphi) dphi                  rnea(q, dq, 0) on a model without gravity
G       T^T G(phi)                             computeGeneralizedGravity
F       T^T F(dphi)                            T^T F(dphi) from the URDF's <dynamics> tags
dMdt    T^T dM/dt T (CasADi AD)                computeRNEADerivatives (exact dM/dq) . dq
tau     T^T (M ddphi + C dphi + G + F)         rnea(q, dq, ddq) + friction
======  =====================================  ===========================================

A term agrees when its largest absolute error over the samples is at most
``atol + rtol * scale``, with ``scale`` the largest magnitude of the term over
the samples.  Default rtol = 1e-9: both sides are double-precision
evaluations of a few dozen operations (rounding ~ 1e-15 relative), while a
1 % change of one inertial parameter or a 1 mm shift of a joint moves the
terms by ~ 1e-4 relative or more, so the threshold separates the two by five
orders of magnitude either way.

Besides agreement, the check reports the model properties the paper states:
symmetry and positive definiteness of M, skew-symmetry of dM/dt - 2C for both
models (dM/dt exact; central finite differences as a third, independent
route), whether each model's C is the Christoffel-symbol matrix of its M,
whether G is the gradient of a potential, and Property 1's constants.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify._check import integer, require_type
from assc_verify.errors import OptionError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.bounds import Property1Result, property1_bounds
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel, coriolis_matrix, friction, gravity, mass_matrix
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters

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


@dataclass(frozen=True)
class CrossCheckResult:
    """Everything :func:`crosscheck` found.  :meth:`to_dict` is the CLI's JSON."""

    urdf: str
    samples: int
    seed: int
    tolerance: Tolerance
    q_lower: list[float]
    q_upper: list[float]
    velocity_limit: list[float]
    terms: dict[str, TermComparison]
    symmetry: dict[str, float]
    min_eigenvalue: dict[str, float]
    skew_paper: SkewCheck
    skew_urdf: SkewCheck
    christoffel_paper: ChristoffelCheck
    christoffel_urdf: ChristoffelCheck
    gravity: GravityCheck
    property1: Property1Result
    wall_time_s: float = field(default=0.0)
    sample_errors: dict[str, Array] = field(default_factory=dict, repr=False, compare=False)
    """Per-sample largest absolute error of each term, (N,) each (not in :meth:`to_dict`)."""
    extra: dict[str, Any] = field(default_factory=dict, compare=False)
    """Further keys of :meth:`to_dict` (a user model's cross-check adds its own, see crosscheck_model)."""

    @property
    def agree(self) -> bool:
        """Every term agrees within tolerance."""
        return all(t.agree for t in self.terms.values())

    @property
    def disagreeing(self) -> list[str]:
        """Names of the terms that do not agree."""
        return [n for n, t in self.terms.items() if not t.agree]

    @property
    def symmetric(self) -> dict[str, bool]:
        """M symmetric within tolerance, per model."""
        s = self.terms["M"].scale
        return {k: v <= self.tolerance.bound(s) for k, v in self.symmetry.items()}

    @property
    def positive_definite(self) -> dict[str, bool]:
        """M positive definite at every sample, per model."""
        return {k: v > 0.0 for k, v in self.min_eigenvalue.items()}

    def to_dict(self) -> dict[str, Any]:
        """The machine-readable result (the keys of ``assc-verify crosscheck --json``)."""
        return {
            "agree": self.agree,
            "disagreeing": self.disagreeing,
            "urdf": self.urdf,
            "samples": self.samples,
            "seed": self.seed,
            "tolerance": asdict(self.tolerance),
            "joint_box": {"q_lower": self.q_lower, "q_upper": self.q_upper, "velocity_limit": self.velocity_limit},
            "terms": {k: asdict(v) for k, v in self.terms.items()},
            "symmetric": self.symmetric,
            "symmetry_max_abs": self.symmetry,
            "positive_definite": self.positive_definite,
            "min_eigenvalue": self.min_eigenvalue,
            "skew_paper": asdict(self.skew_paper),
            "skew_urdf": asdict(self.skew_urdf),
            "christoffel": self.christoffel_paper.holds,
            "christoffel_paper": asdict(self.christoffel_paper),
            "christoffel_urdf": asdict(self.christoffel_urdf),
            "gravity_is_gradient": self.gravity.is_gradient,
            "gravity": asdict(self.gravity),
            "property1": _property1_dict(self.property1),
            "wall_time_s": self.wall_time_s,
            **self.extra,
        }


def _property1_dict(p1: Property1Result) -> dict[str, Any]:
    d = p1.to_dict()
    out: dict[str, Any] = {k: d[k]["value"] for k in ("m_min", "m_max", "c_C", "b_C", "b_G")}
    out["attained"] = {k: {"phi": d[k]["phi"], "dphi": d[k]["dphi"]} for k in ("m_min", "m_max", "c_C", "b_C", "b_G")}
    out["velocity_box"] = d["velocity_box"]
    out["homogeneity_error"] = d["homogeneity_error"]
    out["grid"] = d["grid"]
    out["norm"] = "spectral; m_min = min lambda_min(M), m_max = max lambda_max(M)"
    return out


# ----------------------------------------------------------------------------- checkers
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
    params: PaperParameters,
    urdf: RigidBodyModel,
    amap: AngleMap,
    sym: SymbolicPaperModel,
    q_lo: Array,
    q_hi: Array,
    rng: np.random.Generator,
    tol: Tolerance,
    n_paths: int = 64,
    *,
    G_phi: Callable[[Array], Array] | None = None,
    dG_dphi: Callable[[Array], Array] | None = None,
) -> GravityCheck:
    """Is a gravity vector a gradient, and is it the gradient of the URDF's potential?

    Args:
        params, urdf, amap, sym: the models.
        q_lo, q_hi: joint box to draw paths in [rad].
        rng: random generator for the paths.
        tol: thresholds.
        n_paths: number of random triangles and segments.
        G_phi: gravity as a function of phi, (N, n) -> (N, n) (default: eq. 18's).
        dG_dphi: its Jacobian, (N, n) -> (N, n, n) (default: eq. 18's by CasADi AD).
    """
    G_fun = G_phi or (lambda x: gravity(x, params))
    J_fun = dG_dphi or (lambda x: sym.batch("dGdphi", x, None, params))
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


# ----------------------------------------------------------------------------- the check
def sample_box(model: RigidBodyModel, limits: JointLimits | None = None) -> tuple[Array, Array, Array]:
    """The joint box and rate limits to sample: the URDF's, where it declares finite ones.

    Returns:
        (q_lower, q_upper, velocity_limit), each (3,).
    """
    lim = limits or JointLimits()
    lo, hi, v = model.lower, model.upper, model.velocity_limit
    bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi <= lo) | (np.abs(hi - lo) > 1e3)
    lo = np.where(bad, lim.lower, lo)
    hi = np.where(bad, lim.upper, hi)
    v = np.where(~np.isfinite(v) | (v <= 0), lim.velocity, v)
    return lo, hi, v


def draw_samples(
    rng: np.random.Generator, lo: Array, hi: Array, vlim: Array, samples: int
) -> tuple[Array, Array, Array]:
    """Uniform samples of the cross-check: q in [lo, hi], dq in +/- vlim, ddq in +/- 10 vlim, (samples, n) each."""
    n = np.size(lo)
    q = rng.uniform(lo, hi, (samples, n))
    dq = rng.uniform(-vlim, vlim, (samples, n))
    ddq = rng.uniform(-10.0 * vlim, 10.0 * vlim, (samples, n))
    return q, dq, ddq


@dataclass(frozen=True)
class UrdfSide:
    """The URDF side of a cross-check at N samples, in joint angles q (Pinocchio; exact dM/dq)."""

    M: Array
    C: Array
    Cv: Array
    G: Array
    F: Array
    Mdot: Array
    Mdot_fd: Array
    Cchr: Array
    tau: Array


def urdf_side(urdf: RigidBodyModel, q: Array, dq: Array, ddq: Array, amap: AngleMap, h: float) -> UrdfSide:
    """Every URDF-side term at the samples; ``h`` is the finite-difference step of the second dM/dt [s]."""
    F = urdf.friction_torque(dq, amap)
    D = urdf.mass_matrix_jacobian(q)
    return UrdfSide(
        M=urdf.mass_matrix(q),
        C=urdf.coriolis_matrix(q, dq),
        Cv=urdf.coriolis_vector(q, dq),
        G=urdf.gravity(q),
        F=F,
        Mdot=urdf.mass_matrix_dot(q, dq, D),
        Mdot_fd=(urdf.mass_matrix(q + h * dq) - urdf.mass_matrix(q - h * dq)) / (2 * h),
        Cchr=christoffel_from_jacobian(D, dq),
        tau=urdf.rnea(q, dq, ddq) + F,
    )


def term_pairs(
    amap: AngleMap, dphi: Array, M: Array, C: Array, G: Array, F: Array, Mdot: Array, tau: Array, u: UrdfSide
) -> dict[str, tuple[Array, Array]]:
    """(model side mapped to q, URDF side) for each term of :data:`TERMS`; the model side is in phi."""
    to_q = amap.matrix_q_from_phi
    return {
        "M": (to_q(M), u.M),
        "C": (to_q(C), u.C),
        "Cv": (amap.tau_q_from_phi(np.einsum("nij,nj->ni", C, dphi)), u.Cv),
        "G": (amap.tau_q_from_phi(G), u.G),
        "F": (amap.tau_q_from_phi(F), u.F),
        "dMdt": (to_q(Mdot), u.Mdot),
        "tau": (amap.tau_q_from_phi(tau), u.tau),
    }


MAX_SAMPLES = 1_000_000
"""Samples a cross-check may draw (about 5 KB of arrays each, so a few GiB)."""


def crosscheck(
    urdf: RigidBodyModel,
    params: PaperParameters | None = None,
    *,
    samples: int = 1000,
    seed: int = 0,
    tolerance: Tolerance | None = None,
    angle_map: AngleMap = SCORBOT_ANGLE_MAP,
    property1_grid: int = 121,
) -> CrossCheckResult:
    """Cross-check eq. (18) against a URDF model at seeded random samples.

    Samples q uniformly in the URDF's joint box, dq and ddq uniformly in
    +/- its velocity limit (ddq in +/- 10 x that number, in rad/s^2).

    Args:
        urdf: the Pinocchio model (three revolute joints, see
            :meth:`RigidBodyModel.require_paper_structure`).
        params: the paper's parameter table (default: as printed).
        samples: number of random samples, >= 1.
        seed: seed of the random generator.
        tolerance: thresholds (default :class:`Tolerance`).
        angle_map: phi = T q.
        property1_grid: grid points per axis for Property 1.

    Returns:
        :class:`CrossCheckResult`.

    Raises:
        OptionError: samples < 1 or a negative seed.
        StructureError: the URDF does not have three revolute joints in series.
    """
    require_type("urdf", urdf, RigidBodyModel, "a RigidBodyModel (load one with load_scorbot(path))")
    if params is not None:
        require_type("params", params, PaperParameters)
    integer("samples", samples, 1, MAX_SAMPLES, "about 5 KB of arrays per sample")
    integer("seed", seed, 0)
    t0 = time.perf_counter()
    urdf.require_paper_structure()
    p = params or PaperParameters()
    tol = tolerance or Tolerance()
    rng = np.random.default_rng(seed)
    amap = angle_map
    sym = SymbolicPaperModel()

    lo, hi, vlim = sample_box(urdf)
    q, dq, ddq = draw_samples(rng, lo, hi, vlim, samples)
    phi, dphi, ddphi = amap.phi_from_q(q), amap.phi_from_q(dq), amap.phi_from_q(ddq)

    # paper side, in phi
    M_p = mass_matrix(phi, p)
    C_p = coriolis_matrix(phi, dphi, p)
    G_p = gravity(phi, p)
    F_p = friction(dphi, p)
    Mdot_p = sym.batch("dMdt", phi, dphi, p)
    Cchr_p = sym.batch("christoffel_C", phi, dphi, p)
    h = tol.fd_step
    Mdot_p_fd = (mass_matrix(phi + h * dphi, p) - mass_matrix(phi - h * dphi, p)) / (2 * h)
    tau_p = np.einsum("nij,nj->ni", M_p, ddphi) + np.einsum("nij,nj->ni", C_p, dphi) + G_p + F_p

    u = urdf_side(urdf, q, dq, ddq, amap, h)
    pairs = term_pairs(amap, dphi, M_p, C_p, G_p, F_p, Mdot_p, tau_p, u)
    terms = {k: compare_term(k, a, b, phi, dphi, tol) for k, (a, b) in pairs.items()}
    p1 = property1_bounds(p, lo, hi, vlim, grid=property1_grid, angle_map=amap, symbolic=sym)
    return compared(
        urdf, samples, seed, tol, tol, lo, hi, vlim, pairs, terms, M_p, C_p, Mdot_p, Mdot_p_fd, Cchr_p, u, rng,
        lambda: gravity_check(p, urdf, amap, sym, lo, hi, rng, tol), p1, t0,
    )  # fmt: skip


def compared(
    urdf: RigidBodyModel,
    samples: int,
    seed: int,
    tol: Tolerance,
    tol_model: Tolerance,
    lo: Array,
    hi: Array,
    vlim: Array,
    pairs: dict[str, tuple[Array, Array]],
    terms: dict[str, TermComparison],
    M_p: Array,
    C_p: Array,
    Mdot_p: Array,
    Mdot_p_fd: Array,
    Cchr_p: Array,
    u: Any,
    rng: np.random.Generator,
    gravity: Callable[[], GravityCheck],
    property1: Property1Result,
    t0: float,
    extra: dict[str, Any] | None = None,
) -> CrossCheckResult:
    """The cross-check's result from both sides' terms: the paper's eq. (18) and a user's closed form alike.

    The model side's own checks (skew-symmetry, Christoffel) are judged at ``tol_model`` (a user model's
    derivatives are differences, so their tolerance is looser), the URDF side's at ``tol``; the random
    vectors of the skew checks are drawn from ``rng`` in this order, before ``gravity()`` draws its own.
    """
    (asym_p, eig_p), (asym_u, eig_u) = inertia_properties(M_p), inertia_properties(u.M)
    return CrossCheckResult(
        urdf=urdf.source,
        samples=int(samples),
        seed=int(seed),
        tolerance=tol,
        q_lower=lo.tolist(),
        q_upper=hi.tolist(),
        velocity_limit=vlim.tolist(),
        terms=terms,
        symmetry={"paper": asym_p, "urdf": asym_u},
        min_eigenvalue={"paper": eig_p, "urdf": eig_u},
        skew_paper=skew_check(Mdot_p, C_p, Mdot_p_fd, tol_model, rng),
        skew_urdf=skew_check(u.Mdot, u.C, u.Mdot_fd, tol, rng),
        christoffel_paper=christoffel_check(C_p, Cchr_p, tol_model),
        christoffel_urdf=christoffel_check(u.C, u.Cchr, tol),
        gravity=gravity(),
        property1=property1,
        wall_time_s=time.perf_counter() - t0,
        sample_errors={k: sample_errors(a, b) for k, (a, b) in pairs.items()},
        extra=extra or {},
    )


@dataclass(frozen=True)
class SkewPath:
    """Skew-symmetry residual max |N + N^T|, N = dM/dt - 2C, along a joint path.

    Attributes:
        t: times (K,) [s].
        q: joint angles (K, 3) [rad].
        dq: their time derivatives (K, 3) [rad/s].
        paper: residual of eq. (18)'s C.
        urdf: residual of Pinocchio's C.
        alternative: residual of a C with the same C dphi that is not the
            Christoffel one (:attr:`SymbolicPaperModel.alternative_C`).
        quadratic_paper: |x^T N x| for eq. (18), x a fixed unit vector.
    """

    t: Array
    q: Array
    dq: Array
    paper: Array
    urdf: Array
    alternative: Array
    quadratic_paper: Array


def skew_along_path(
    urdf: RigidBodyModel,
    params: PaperParameters | None = None,
    *,
    duration: float = 10.0,
    points: int = 501,
    angle_map: AngleMap = SCORBOT_ANGLE_MAP,
) -> SkewPath:
    """Property 2 along a smooth path that sweeps 80 % of each joint's range.

    q_i(t) = mid_i + 0.4 range_i sin(w_i t + i), with w = (0.7, 1.1, 1.7) rad/s.
    """
    if not (np.isfinite(duration) and duration > 0):
        raise OptionError("duration", duration, "must be finite and > 0")
    if points < 2:
        raise OptionError("points", points, "must be >= 2")
    p = params or PaperParameters()
    lo, hi, _ = sample_box(urdf)
    mid, amp = 0.5 * (lo + hi), 0.4 * (hi - lo)
    w = np.array([0.7, 1.1, 1.7])
    off = np.arange(3.0)
    t = np.linspace(0.0, duration, points)
    q = mid + amp * np.sin(np.outer(t, w) + off)
    dq = amp * w * np.cos(np.outer(t, w) + off)
    phi, dphi = angle_map.phi_from_q(q), angle_map.phi_from_q(dq)
    sym = SymbolicPaperModel()
    Md_p = sym.batch("dMdt", phi, dphi, p)

    def resid(Mdot: Array, C: Array) -> Array:
        N = Mdot - 2.0 * C
        return np.abs(N + np.swapaxes(N, 1, 2)).reshape(points, -1).max(axis=1)

    N_p = Md_p - 2.0 * coriolis_matrix(phi, dphi, p)
    x = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    return SkewPath(
        t=t,
        q=q,
        dq=dq,
        paper=resid(Md_p, coriolis_matrix(phi, dphi, p)),
        urdf=resid(urdf.mass_matrix_dot(q, dq), urdf.coriolis_matrix(q, dq)),
        alternative=resid(Md_p, sym.batch("alternative_C", phi, dphi, p)),
        quadratic_paper=np.abs(np.einsum("i,nij,j->n", x, N_p, x)),
    )
