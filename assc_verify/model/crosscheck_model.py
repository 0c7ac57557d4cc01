"""Cross-check of a user's closed form against a URDF model, with every check of the paper's cross-check.

The two independent computations, per term:

======  ==========================================  ===========================================
term    user side (its coordinates phi, mapped)     URDF side (Pinocchio, joint angles q)
======  ==========================================  ===========================================
M       T^T M(phi) T                                crba
C       T^T C(phi, dphi) T                          computeCoriolisMatrix
Cv      T^T C(phi, dphi) dphi                       rnea(q, dq, 0) without gravity
G       T^T G(phi)                                  computeGeneralizedGravity
F       T^T F(dphi) (zero if the model has none)    the URDF's ``<dynamics>`` on dphi = T dq
dMdt    T^T dM/dt T (central differences)           computeRNEADerivatives (exact dM/dq) . dq
tau     T^T (M ddphi + C dphi + G + F)              rnea(q, dq, ddq) + friction
======  ==========================================  ===========================================

A user's model is plain NumPy, so its derivatives (dM/dt, dM/dphi for the
Christoffel test, dG/dphi for the curl) are central differences with step
``DERIVATIVE_STEP`` (truncation ~ h^2 ~ 1e-10, rounding ~ eps/h ~ 2e-11
relative); the checks that use them compare at ``fd_rtol`` (1e-6) instead of
``rtol``, which still separates a model from one with a changed sign or
length by orders of magnitude (tests/test_user_model.py).  The skew check's
second, independent dM/dt uses the tolerance's own ``fd_step`` (1e-6).

Property 1's constants come from the samples (the paper's closed form has a
grid-and-IPOPT search, :func:`assc_verify.model.bounds.property1_bounds`):
sampled extremes bound the true ones from inside.  The regressor fit asks
whether the user's torques are those of *some* rigid body with the URDF's
kinematic structure (Pinocchio's joint-torque regressor, least squares).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from assc_verify._check import integer
from assc_verify.dynamics.user import UserModel
from assc_verify.model.bounds import Extremum, Property1Result
from assc_verify.model.crosscheck import (
    MAX_SAMPLES,
    CrossCheckResult,
    Tolerance,
    christoffel_from_jacobian,
    compare_term,
    compared,
    draw_samples,
    gravity_check,
    term_pairs,
    urdf_side,
)
from assc_verify.model.pinocchio_model import RigidBodyModel

Array = NDArray[np.float64]
DERIVATIVE_STEP = 1e-5
"""Step of the central differences of a user's model [rad or rad/s]."""


def _d2(f: Any, x: Array, direction: Array, h: float = DERIVATIVE_STEP) -> Array:
    """Central difference of f along ``direction`` at x (both (N, n))."""
    return (f(x + h * direction) - f(x - h * direction)) / (2 * h)


def box(urdf: RigidBodyModel) -> tuple[Array, Array, Array]:
    """The URDF's joint box and rate limits; +/- pi and 2 rad/s where it declares none."""
    lo, hi, v = urdf.lower, urdf.upper, urdf.velocity_limit
    bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi <= lo) | (np.abs(hi - lo) > 1e3)
    lo = np.where(bad, -np.pi, lo)
    hi = np.where(bad, np.pi, hi)
    v = np.where(~np.isfinite(v) | (v <= 0), 2.0, v)
    return lo, hi, v


def sampled_property1(M: Array, C: Array, G: Array, dphi: Array, C2: Array, vlim: Array, phi: Array) -> Property1Result:
    """Property 1's constants as extremes over the samples (``grid`` = 0 marks them as sampled)."""
    eig = np.linalg.eigvalsh(M)
    normC = np.linalg.norm(C, ord=2, axis=(1, 2))
    speed = np.linalg.norm(dphi, axis=1)
    cC = np.where(speed > 0, normC / np.where(speed > 0, speed, 1.0), 0.0)
    normG = np.linalg.norm(G, axis=1)

    def ext(values: NDArray[np.floating[Any]], arg: int, with_rate: bool) -> Extremum:
        return Extremum(float(values[arg]), phi[arg].tolist(), dphi[arg].tolist() if with_rate else None, False)

    return Property1Result(
        m_min=ext(eig[:, 0], int(np.argmin(eig[:, 0])), False),
        m_max=ext(eig[:, -1], int(np.argmax(eig[:, -1])), False),
        c_C=ext(cC, int(np.argmax(cC)), True),
        b_C=ext(normC, int(np.argmax(normC)), True),
        b_G=ext(normG, int(np.argmax(normG)), False),
        velocity_box=vlim.tolist(),
        homogeneity_error=float(np.abs(C2 - 2 * C).max()),
        grid=0,
    )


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


def crosscheck_model(
    urdf: RigidBodyModel,
    model: UserModel,
    *,
    samples: int = 1000,
    seed: int = 0,
    tolerance: Tolerance | None = None,
    fit_samples: int = 200,
) -> CrossCheckResult:
    """Cross-check a user's closed form against a URDF (see the module docstring).

    Args:
        urdf: the Pinocchio model (its joints in the order of the model's coordinates, through ANGLE_MAP).
        model: from :func:`assc_verify.dynamics.user.load_user_model`.
        samples: random states, >= 1.
        seed: random seed, >= 0.
        tolerance: thresholds (default :class:`Tolerance`).
        fit_samples: states of the regressor fit (at most ``samples``).

    Returns:
        :class:`CrossCheckResult`; ``to_dict()`` adds ``model``, ``derivatives``,
        ``property1_method`` and the regressor fit.

    Raises:
        OptionError: bad samples or seed; UserModelError: the model misbehaves at a sample.
    """
    integer("samples", samples, 1, MAX_SAMPLES, "about 5 KB of arrays per sample")
    integer("seed", seed, 0)
    if model.n != urdf.nv:
        from assc_verify.errors import UserModelError

        raise UserModelError(model.spec, f"has {model.n} coordinates; the URDF {urdf.source} has {urdf.nv} joints")
    t0 = time.perf_counter()
    tol = tolerance or Tolerance()
    tol_d = Tolerance(rtol=tol.fd_rtol, atol=tol.atol, fd_rtol=tol.fd_rtol, fd_step=tol.fd_step)
    rng = np.random.default_rng(seed)
    amap = model.angle_map
    lo, hi, vlim = box(urdf)
    q, dq, ddq = draw_samples(rng, lo, hi, vlim, samples)
    phi, dphi, ddphi = amap.phi_from_q(q), amap.phi_from_q(dq), amap.phi_from_q(ddq)
    n = model.n

    def Mf(x: Array) -> Array:
        return model.batch(x, np.zeros_like(x)).M

    def Gf(x: Array) -> Array:
        return model.batch(x, np.zeros_like(x)).G

    # user side, in phi
    M_p, C_p, G_p, F_p = model.batch(phi, dphi)
    C2_p = model.batch(phi, 2.0 * dphi).C
    Mdot_p = _d2(Mf, phi, dphi)
    h = tol.fd_step
    Mdot_p_fd = (Mf(phi + h * dphi) - Mf(phi - h * dphi)) / (2 * h)
    eye = np.eye(n)
    D_p = np.stack([_d2(Mf, phi, np.broadcast_to(eye[k], phi.shape)) for k in range(n)], axis=-1)
    Cchr_p = christoffel_from_jacobian(D_p, dphi)
    tau_p = np.einsum("nij,nj->ni", M_p, ddphi) + np.einsum("nij,nj->ni", C_p, dphi) + G_p + F_p

    u = urdf_side(urdf, q, dq, ddq, amap, h)
    pairs = term_pairs(amap, dphi, M_p, C_p, G_p, F_p, Mdot_p, tau_p, u)
    terms = {k: compare_term(k, a, b, phi, dphi, tol_d if k == "dMdt" else tol) for k, (a, b) in pairs.items()}

    def dG(x: Array) -> Array:
        return np.stack([_d2(Gf, x, np.broadcast_to(eye[k], x.shape)) for k in range(n)], axis=-1)

    grav = gravity_check(None, urdf, amap, None, lo, hi, rng, tol_d, G_phi=Gf, dG_dphi=dG)  # type: ignore[arg-type]
    k_fit = min(int(fit_samples), samples)
    tau_nf = amap.tau_q_from_phi(tau_p - F_p)[:k_fit]
    fit = structure_fit(urdf, tau_nf, q[:k_fit], dq[:k_fit], ddq[:k_fit]) if k_fit >= 1 else {}
    fit["fits_structure"] = bool(fit.get("regressor_residual", np.inf) <= tol.fd_rtol)
    extra = {
        "model": model.spec,
        "angle_map": amap.T.tolist(),
        "derivatives": f"user side by central differences (step {DERIVATIVE_STEP:g}); "
        f"dMdt, skew, Christoffel and curl compared at fd_rtol {tol.fd_rtol:g}",
        "property1_method": f"extremes over the {samples} samples (grid 0)",
        **fit,
    }
    return compared(
        urdf, samples, seed, tol, tol_d, lo, hi, vlim, pairs, terms, M_p, C_p, Mdot_p, Mdot_p_fd, Cchr_p, u, rng,
        lambda: grav, sampled_property1(M_p, C_p, G_p, dphi, C2_p, vlim, phi), t0, extra,
    )  # fmt: skip
