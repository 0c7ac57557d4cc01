"""The cross-check of a closed-form model against a URDF model in Pinocchio: one check for every closed form.

A closed form (:class:`ClosedForm`) is the model side: eq. (18) with its angle map
(:class:`assc_verify.robots.scorbot.eq18_check.Eq18Model`, exact CasADi derivatives, Property 1 by grid and
IPOPT) or a user's NumPy function (:class:`DifferencedModel`, derivatives by central differences, Property 1
from the samples).  Two independent computations of each term must agree:

======  =====================================  ===========================================
term    model side (its coordinates phi,       URDF side (Pinocchio, joint angles q)
        mapped to q)
======  =====================================  ===========================================
M       T^T M(phi) T                           crba
C       T^T C(phi, dphi) T                     computeCoriolisMatrix
Cv      T^T C(phi, dphi) dphi                  rnea(q, dq, 0) on a model without gravity
G       T^T G(phi)                             computeGeneralizedGravity
F       T^T F(dphi)                            T^T F(dphi) from the URDF's <dynamics> tags
dMdt    T^T dM/dt T (the model's derivative)   computeRNEADerivatives (exact dM/dq) . dq
tau     T^T (M ddphi + C dphi + G + F)         rnea(q, dq, ddq) + friction
======  =====================================  ===========================================

A term agrees when its largest absolute error over the samples is at most
``atol + rtol * scale``, with ``scale`` the largest magnitude of the term over
the samples.  Default rtol = 1e-9: both sides are double-precision
evaluations of a few dozen operations (rounding ~ 1e-15 relative), while a
1 % change of one inertial parameter or a 1 mm shift of a joint moves the
terms by ~ 1e-4 relative or more, so the threshold separates the two by five
orders of magnitude either way.  Where the model's derivatives are central
differences (step :data:`DERIVATIVE_STEP`: truncation ~ h^2 ~ 1e-10, rounding
~ eps/h ~ 2e-11 relative), the checks that use them compare at ``fd_rtol``
(1e-6) instead, which still separates a model from one with a changed sign or
length by orders of magnitude (tests/test_user_model.py).

Besides agreement, the check reports the model properties the paper states:
symmetry and positive definiteness of M, skew-symmetry of dM/dt - 2C for both
models (a second, independent dM/dt by central differences of M along the
rate), whether each model's C is the Christoffel-symbol matrix of its M,
whether G is the gradient of a potential, Property 1's constants, and whether
the model's torques are those of *some* rigid body with the URDF's kinematic
structure (Pinocchio's joint-torque regressor, least squares).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from assc_verify._check import integer, require_type
from assc_verify.dynamics.user import UserModel
from assc_verify.errors import UserModelError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.checkers import (
    ChristoffelCheck,
    GravityCheck,
    SkewCheck,
    TermComparison,
    Tolerance,
    christoffel_check,
    christoffel_from_jacobian,
    compare_term,
    gravity_check,
    inertia_properties,
    sample_errors,
    skew_check,
)
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.model.property1 import Property1Result, sampled_property1

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CrossCheckResult:
    """Everything :func:`crosscheck` found.  :meth:`to_dict` is the CLI's JSON.

    The ``*_paper`` fields and the ``"paper"`` keys are the closed form's side, whichever closed form it is
    (eq. (18) or a user's model; the names are kept for the JSON's readers), ``*_urdf`` and ``"urdf"`` Pinocchio's.
    """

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
    """Further keys of :meth:`to_dict`: the closed form, its derivatives, Property 1's method, the regressor fit."""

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


# ----------------------------------------------------------------------------- the check
def sample_box(
    urdf: RigidBodyModel, fallback: tuple[Any, Any, Any] = (-np.pi, np.pi, 2.0)
) -> tuple[Array, Array, Array]:
    """The joint box and rate limits to sample: the URDF's, where it declares finite ones.

    Args:
        urdf: the model whose limits are read.
        fallback: (lower [rad], upper [rad], rate limit [rad/s]) for the joints that declare none (scalars or
            one per joint; default +/- pi and 2 rad/s; a closed form names its own, :attr:`ClosedForm.limits`).

    Returns:
        (q_lower, q_upper, velocity_limit), each (n,).
    """
    lo, hi, v = urdf.lower, urdf.upper, urdf.velocity_limit
    bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi <= lo) | (np.abs(hi - lo) > 1e3)
    lo = np.where(bad, fallback[0], lo)
    hi = np.where(bad, fallback[1], hi)
    v = np.where(~np.isfinite(v) | (v <= 0), fallback[2], v)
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


DERIVATIVE_STEP = 1e-5
"""Step of the central differences of a NumPy closed form's derivatives [rad or rad/s]."""


@runtime_checkable
class ClosedForm(Protocol):
    """The model side of a cross-check: a closed form M, C, G, F in its own coordinates phi = T q.

    Attributes:
        name: what the report and the JSON call it (``model``).
        n: coordinates.
        angle_map: phi = T q.
        limits: (lower [rad], upper [rad], rate [rad/s]) sampled where the URDF declares none.
        exact_derivatives: dM/dt, the Christoffel C and dG/dphi are exact (else differences, judged at
            ``fd_rtol``).
        derivatives: how they are computed, in words.
    """

    @property
    def name(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def angle_map(self) -> AngleMap: ...
    @property
    def limits(self) -> tuple[Any, Any, Any]: ...
    @property
    def exact_derivatives(self) -> bool: ...
    @property
    def derivatives(self) -> str: ...

    def require(self, urdf: RigidBodyModel) -> None:
        """Raise if the URDF does not have the structure the closed form is written for."""
        ...

    def terms(self, phi: Array, dphi: Array) -> tuple[Array, Array, Array, Array]:
        """(M, C, G, F) at N states, (N, n, n), (N, n, n), (N, n), (N, n)."""
        ...

    def mass_matrix(self, phi: Array) -> Array:
        """M at N angles, (N, n, n)."""
        ...

    def gravity(self, phi: Array) -> Array:
        """G at N angles, (N, n)."""
        ...

    def mass_matrix_dot(self, phi: Array, dphi: Array) -> Array:
        """dM/dt = sum_k dM/dphi_k dphi_k, (N, n, n)."""
        ...

    def christoffel(self, phi: Array, dphi: Array) -> Array:
        """The Christoffel-symbol Coriolis matrix of the model's own M, (N, n, n)."""
        ...

    def gravity_jacobian(self, phi: Array) -> Array:
        """dG/dphi, (N, n, n)."""
        ...

    def property1(
        self, phi: Array, dphi: Array, M: Array, C: Array, G: Array, box: tuple[Array, Array, Array]
    ) -> tuple[Property1Result, str]:
        """Property 1's constants over the joint box (with the sampled terms at hand) and how they were found."""
        ...


def _d2(f: Callable[[Array], Array], x: Array, direction: Array, h: float = DERIVATIVE_STEP) -> Array:
    """Central difference of f along ``direction`` at x (both (N, n))."""
    return (f(x + h * direction) - f(x - h * direction)) / (2 * h)


class DifferencedModel:
    """A user's NumPy closed form (:class:`~assc_verify.dynamics.user.UserModel`) as a :class:`ClosedForm`.

    Its derivatives are central differences of its own M and G (step :data:`DERIVATIVE_STEP`), and Property 1's
    constants are the extremes over the cross-check's samples: sampled extremes bound the true ones from inside.
    """

    exact_derivatives = False
    limits: tuple[Any, Any, Any] = (-np.pi, np.pi, 2.0)

    def __init__(self, model: UserModel) -> None:
        self.model = model
        self.name = model.spec
        self.n = model.n
        self.angle_map = model.angle_map
        self.derivatives = f"user side by central differences (step {DERIVATIVE_STEP:g})"

    def require(self, urdf: RigidBodyModel) -> None:
        if self.n != urdf.nv:
            raise UserModelError(self.name, f"has {self.n} coordinates; the URDF {urdf.source} has {urdf.nv} joints")

    def terms(self, phi: Array, dphi: Array) -> tuple[Array, Array, Array, Array]:
        M, C, G, F = self.model.batch_terms(phi, dphi)
        return M, C, G, F

    def mass_matrix(self, phi: Array) -> Array:
        return self.model.batch_terms(phi, np.zeros_like(phi)).M

    def gravity(self, phi: Array) -> Array:
        return self.model.batch_terms(phi, np.zeros_like(phi)).G

    def _partials(self, f: Callable[[Array], Array], x: Array) -> Array:
        eye = np.eye(self.n)
        return np.stack([_d2(f, x, np.broadcast_to(eye[k], x.shape)) for k in range(self.n)], axis=-1)

    def mass_matrix_dot(self, phi: Array, dphi: Array) -> Array:
        return _d2(self.mass_matrix, phi, dphi)

    def christoffel(self, phi: Array, dphi: Array) -> Array:
        return christoffel_from_jacobian(self._partials(self.mass_matrix, phi), dphi)

    def gravity_jacobian(self, phi: Array) -> Array:
        return self._partials(self.gravity, phi)

    def property1(
        self, phi: Array, dphi: Array, M: Array, C: Array, G: Array, box: tuple[Array, Array, Array]
    ) -> tuple[Property1Result, str]:
        C2 = self.model.batch_terms(phi, 2.0 * dphi).C
        return sampled_property1(M, C, G, dphi, C2, box[2], phi), f"extremes over the {phi.shape[0]} samples (grid 0)"


def structure_fit(urdf: RigidBodyModel, tau: Array, q: Array, dq: Array, ddq: Array) -> dict[str, Any]:
    """Least-squares fit of the URDF structure's inertial parameters to torques tau (N, n) [N m]."""
    m = urdf.model
    d = m.createData()
    Y = np.vstack([pin.computeJointTorqueRegressor(m, d, q[k], dq[k], ddq[k]) for k in range(q.shape[0])])
    t = tau.reshape(-1)
    theta, *_ = np.linalg.lstsq(Y, t, rcond=None)
    sv = np.linalg.svd(Y, compute_uv=False)
    rank = int(np.sum(sv > max(Y.shape) * np.finfo(float).eps * sv[0]))
    return {
        "regressor_residual": float(np.linalg.norm(Y @ theta - t) / max(float(np.linalg.norm(t)), 1e-300)),
        "regressor_rank": rank,
        "regressor_parameters": int(Y.shape[1]),
        "regressor_samples": int(q.shape[0]),
    }


MAX_SAMPLES = 1_000_000
"""Samples a cross-check may draw (about 5 KB of arrays each, so a few GiB)."""


def crosscheck(
    urdf: RigidBodyModel,
    model: ClosedForm | UserModel,
    *,
    samples: int = 1000,
    seed: int = 0,
    tolerance: Tolerance | None = None,
    fit_samples: int = 200,
) -> CrossCheckResult:
    """Cross-check a closed form against a URDF model at seeded random samples (see the module docstring).

    Samples q uniformly in the URDF's joint box (the closed form's :attr:`~ClosedForm.limits` where the URDF
    declares none), dq and ddq uniformly in +/- its velocity limit (ddq in +/- 10 x that number, in rad/s^2).

    Args:
        urdf: the Pinocchio model (its joints in the order of the model's coordinates, through the angle map).
        model: the closed form: eq. (18) (:class:`assc_verify.robots.scorbot.eq18_check.Eq18Model`), a user's
            (:func:`assc_verify.dynamics.user.load_user_model`, taken as a :class:`DifferencedModel`) or any
            :class:`ClosedForm`.
        samples: number of random samples, >= 1.
        seed: seed of the random generator.
        tolerance: thresholds (default :class:`Tolerance`).
        fit_samples: states of the regressor fit (at most ``samples``).

    Returns:
        :class:`CrossCheckResult`; ``to_dict()`` adds ``model``, ``angle_map``, ``derivatives``,
        ``property1_method`` and the regressor fit.

    Raises:
        OptionError: samples < 1 or a negative seed.  StructureError / UserModelError: the URDF does not have
        the structure the closed form is written for; UserModelError: a user's model misbehaves at a sample.
    """
    require_type("urdf", urdf, RigidBodyModel, "a RigidBodyModel (load one with assc_verify.load_robot)")
    side = DifferencedModel(model) if isinstance(model, UserModel) else model
    require_type("model", side, ClosedForm, "a ClosedForm (Eq18Model, or a user's model from load_user_model)")
    integer("samples", samples, 1, MAX_SAMPLES, "about 5 KB of arrays per sample")
    integer("seed", seed, 0)
    k_fit = integer("fit_samples", fit_samples, 0, MAX_SAMPLES, "states of the regressor fit")
    t0 = time.perf_counter()
    side.require(urdf)
    tol = tolerance or Tolerance()
    # the checks that use the model's derivatives: at rtol where they are exact, at fd_rtol where differences
    tol_d = tol if side.exact_derivatives else Tolerance(tol.fd_rtol, tol.atol, tol.fd_rtol, tol.fd_step)
    rng = np.random.default_rng(seed)
    amap = side.angle_map
    lo, hi, vlim = sample_box(urdf, side.limits)
    q, dq, ddq = draw_samples(rng, lo, hi, vlim, samples)
    phi, dphi, ddphi = amap.phi_from_q(q), amap.phi_from_q(dq), amap.phi_from_q(ddq)

    # model side, in phi
    M_p, C_p, G_p, F_p = side.terms(phi, dphi)
    Mdot_p = side.mass_matrix_dot(phi, dphi)
    Cchr_p = side.christoffel(phi, dphi)
    h = tol.fd_step
    Mdot_p_fd = (side.mass_matrix(phi + h * dphi) - side.mass_matrix(phi - h * dphi)) / (2 * h)
    tau_p = np.einsum("nij,nj->ni", M_p, ddphi) + np.einsum("nij,nj->ni", C_p, dphi) + G_p + F_p

    u = urdf_side(urdf, q, dq, ddq, amap, h)
    pairs = term_pairs(amap, dphi, M_p, C_p, G_p, F_p, Mdot_p, tau_p, u)
    terms = {k: compare_term(k, a, b, phi, dphi, tol_d if k == "dMdt" else tol) for k, (a, b) in pairs.items()}
    p1, p1_method = side.property1(phi, dphi, M_p, C_p, G_p, (lo, hi, vlim))
    # the random vectors of the skew checks are drawn in this order, then the gravity check's paths
    skew_model = skew_check(Mdot_p, C_p, Mdot_p_fd, tol_d, rng)
    skew_urdf = skew_check(u.Mdot, u.C, u.Mdot_fd, tol, rng)
    grav = gravity_check(side.gravity, side.gravity_jacobian, urdf, amap, lo, hi, rng, tol_d)
    k_fit = min(k_fit, samples)
    fit: dict[str, Any] = {}
    if k_fit >= 1:
        tau_nf = amap.tau_q_from_phi(tau_p - F_p)[:k_fit]
        fit = structure_fit(urdf, tau_nf, q[:k_fit], dq[:k_fit], ddq[:k_fit])
    fit["fits_structure"] = bool(fit.get("regressor_residual", np.inf) <= tol.fd_rtol)
    judged = "rtol" if side.exact_derivatives else f"fd_rtol {tol.fd_rtol:g}"
    extra = {
        "model": side.name,
        "angle_map": amap.T.tolist(),
        "derivatives": f"{side.derivatives}; dMdt, skew, Christoffel and curl compared at {judged}",
        "property1_method": p1_method,
        **fit,
    }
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
        skew_paper=skew_model,
        skew_urdf=skew_urdf,
        christoffel_paper=christoffel_check(C_p, Cchr_p, tol_d),
        christoffel_urdf=christoffel_check(u.C, u.Cchr, tol),
        gravity=grav,
        property1=p1,
        wall_time_s=time.perf_counter() - t0,
        sample_errors={k: sample_errors(a, b) for k, (a, b) in pairs.items()},
        extra=extra,
    )
