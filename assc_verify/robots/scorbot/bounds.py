"""Property 1 of the paper for eq. (18): bounds on M, C and G over the joint box, by grid and IPOPT.

    m_min <= ||M(phi)|| <= m_max,   ||C(phi, dphi)|| <= b_C,   ||G(phi)|| <= b_G

Norms are spectral (induced 2-norms).  The library reports m_min as the
smallest eigenvalue of M over the box (the bound the Lyapunov argument uses,
m_min I <= M) and m_max as the largest.  C is linear in dphi, so no constant
bounds it for all velocities; the library reports

* c_C, the largest ||C(phi, dphi)|| over the box and unit ||dphi||, so that
  ||C|| <= c_C ||dphi|| everywhere, and
* b_C over the box and a velocity box |dq_i| <= v_i (the URDF's rate limits),
  which, since ||C|| is convex in dphi, is attained at a vertex.

Each extremum is found on a grid over (q2, q3) (eq. 18 does not depend on
phi1), then refined by IPOPT (through CasADi) from the best grid point and
re-evaluated with NumPy at the refined point; the better of the two is kept.
Joint box and velocities are in the URDF's joint angles q; the configurations
where extrema are attained are reported in the paper's angles phi.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from assc_verify.errors import OptionError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.property1 import Extremum, Property1Result, spectral_norm
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel, coriolis_matrix, gravity, mass_matrix
from assc_verify.robots.scorbot.params import PaperParameters

Array = NDArray[np.float64]

_IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 200}


def _solve(x: ca.SX, f: ca.SX, g: ca.SX, x0: Array, lbx: Array, ubx: Array, lbg: Array, ubg: Array) -> Array | None:
    solver = ca.nlpsol("p1", "ipopt", {"x": x, "f": f, "g": g}, _IPOPT_OPTIONS)  # type: ignore[arg-type]
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if not solver.stats().get("success", False):
        return None
    return np.clip(np.asarray(sol["x"], dtype=float).ravel(), lbx, ubx)


def _phi_of(q23: Array, amap: AngleMap) -> Array:
    q = np.zeros((q23.shape[0], 3))
    q[:, 1:] = q23
    return amap.phi_from_q(q)


def property1_bounds(
    params: PaperParameters | None = None,
    lower: ArrayLike | None = None,
    upper: ArrayLike | None = None,
    velocity: ArrayLike = 2.0,
    *,
    grid: int = 121,
    angle_map: AngleMap = SCORBOT_ANGLE_MAP,
    symbolic: SymbolicPaperModel | None = None,
) -> Property1Result:
    """Compute Property 1's constants for eq. (18) over a joint box.

    Args:
        params: model parameters (default: the paper's).
        lower, upper: joint box in URDF angles q, (3,) [rad] (default: the
            Scorbot-ER manual's ranges, :class:`JointLimits`).
        velocity: rate limits |dq_i| <= v_i, scalar or (3,) [rad/s].
        grid: grid points per axis over (q2, q3), >= 5.
        angle_map: the phi = T q map.
        symbolic: a prebuilt :class:`SymbolicPaperModel` (built if None).

    Returns:
        :class:`Property1Result`.

    Raises:
        OptionError: grid too small, empty box or non-positive velocity.
    """
    from assc_verify.robots.scorbot.params import JointLimits

    p = params or PaperParameters()
    lim = JointLimits()
    lo = np.asarray(lim.lower if lower is None else lower, dtype=float)
    hi = np.asarray(lim.upper if upper is None else upper, dtype=float)
    v = np.broadcast_to(np.asarray(velocity, dtype=float), (3,)).copy()
    if grid < 5:
        raise OptionError("grid", grid, "must be at least 5 points per axis")
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
        raise OptionError("joint box", (lo.tolist(), hi.tolist()), "must be finite (3,) bounds")
    if np.any(hi <= lo):
        raise OptionError("joint box", (lo.tolist(), hi.tolist()), "upper must exceed lower on every joint")
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise OptionError("velocity", v.tolist(), "rate limits must be finite and > 0")
    sym = symbolic or SymbolicPaperModel()
    T = angle_map.T

    g2, g3 = np.meshgrid(np.linspace(lo[1], hi[1], grid), np.linspace(lo[2], hi[2], grid), indexing="ij")
    q23 = np.column_stack([g2.ravel(), g3.ravel()])
    phi = _phi_of(q23, angle_map)

    # symbolic pieces over x = (q2, q3, ...)
    qs = ca.SX.sym("q23", 2)
    phi_s = ca.mtimes(ca.DM(T), ca.vertcat(0, qs))
    pvec = ca.DM(p.as_vector())
    M_f = sym.function("M")
    C_f = sym.function("C")
    G_f = sym.function("G")
    Ms = M_f(phi_s, ca.DM.zeros(3), pvec)
    box_lo, box_hi = lo[1:], hi[1:]

    # ---- eigenvalues of M
    Mg = mass_matrix(phi, p)
    eig = np.linalg.eigvalsh(Mg)
    results: dict[str, Extremum] = {}
    for key, col, sgn in (("m_min", 0, 1.0), ("m_max", 2, -1.0)):
        k = int(np.argmin(sgn * eig[:, col]))
        best_val, best_q = eig[k, col], q23[k]
        u = ca.SX.sym("u", 3)
        w0 = np.linalg.eigh(Mg[k])[1][:, col]
        sol = _solve(
            ca.vertcat(qs, u),
            sgn * ca.mtimes([u.T, Ms, u]),
            ca.dot(u, u),
            np.concatenate([best_q, w0]),
            np.concatenate([box_lo, -2 * np.ones(3)]),
            np.concatenate([box_hi, 2 * np.ones(3)]),
            np.array([1.0]),
            np.array([1.0]),
        )
        refined = False
        if sol is not None:
            cand = np.linalg.eigvalsh(mass_matrix(_phi_of(sol[None, :2], angle_map), p))[0, col]
            if sgn * cand < sgn * best_val:
                best_val, best_q, refined = cand, sol[:2], True
        results[key] = Extremum(float(best_val), _phi_of(best_q[None], angle_map)[0].tolist(), None, refined)

    # ---- ||G||
    Gn = np.linalg.norm(gravity(phi, p), axis=1)
    k = int(np.argmax(Gn))
    best_val, best_q = Gn[k], q23[k]
    Gs = G_f(phi_s, ca.DM.zeros(3), pvec)
    sol = _solve(qs, -ca.dot(Gs, Gs), ca.SX(0, 1), best_q, box_lo, box_hi, np.zeros(0), np.zeros(0))
    refined = False
    if sol is not None:
        cand = float(np.linalg.norm(gravity(_phi_of(sol[None, :2], angle_map), p)))
        if cand > best_val:
            best_val, best_q, refined = cand, sol[:2], True
    results["b_G"] = Extremum(float(best_val), _phi_of(best_q[None], angle_map)[0].tolist(), None, refined)

    # ---- ||C|| over the velocity box (vertices) and per unit speed
    vertices = np.array(list(itertools.product(*[(-vi, vi) for vi in v])))
    dphi_vertices = angle_map.phi_from_q(vertices)
    dirs = _sphere_directions(48)
    homog = 0.0
    # C is searched on a coarser grid (every third point per axis): the grid
    # only seeds IPOPT, whose refined optimum is re-evaluated below.
    coarse = (np.arange(grid)[:, None] % 3 == 0) & (np.arange(grid)[None, :] % 3 == 0)
    phi_c, q23_c = phi[coarse.ravel()], q23[coarse.ravel()]
    for key, dset, unit in (("b_C", dphi_vertices, False), ("c_C", dirs, True)):
        nphi, nd = phi_c.shape[0], dset.shape[0]
        PH = np.repeat(phi_c, nd, axis=0)
        DP = np.tile(dset, (nphi, 1))
        Cg = coriolis_matrix(PH, DP, p)
        if key == "b_C":
            homog = float(np.abs(coriolis_matrix(PH, 2.0 * DP, p) - 2.0 * Cg).max())
        sig = spectral_norm(Cg)
        k = int(np.argmax(sig))
        best_val, best_q, best_d = sig[k], q23_c[k // nd], DP[k]
        U, _, Vt = np.linalg.svd(Cg[k])
        u, w, d = ca.SX.sym("u", 3), ca.SX.sym("w", 3), ca.SX.sym("d", 3)
        if unit:
            dphi_s, d0 = d, best_d
            dlo, dhi = -2 * np.ones(3), 2 * np.ones(3)
            g = ca.vertcat(ca.dot(u, u), ca.dot(w, w), ca.dot(d, d))
        else:
            dphi_s, d0 = ca.mtimes(ca.DM(T), d), angle_map.q_from_phi(best_d)
            dlo, dhi = -v, v
            g = ca.vertcat(ca.dot(u, u), ca.dot(w, w))
        Cs = C_f(phi_s, dphi_s, pvec)
        sol = _solve(
            ca.vertcat(qs, d, u, w),
            -ca.mtimes([u.T, Cs, w]),
            g,
            np.concatenate([best_q, d0, U[:, 0], Vt[0]]),
            np.concatenate([box_lo, dlo, -2 * np.ones(6)]),
            np.concatenate([box_hi, dhi, 2 * np.ones(6)]),
            np.ones(g.shape[0]),
            np.ones(g.shape[0]),
        )
        refined = False
        if sol is not None:
            dc = sol[2:5]
            if unit:
                dc = dc / max(float(np.linalg.norm(dc)), 1e-300)
            else:
                dc = angle_map.phi_from_q(dc)
            cand = float(np.linalg.norm(coriolis_matrix(_phi_of(sol[None, :2], angle_map)[0], dc, p), 2))
            if cand > best_val:
                best_val, best_q, best_d, refined = cand, sol[:2], dc, True
        results[key] = Extremum(
            float(best_val), _phi_of(best_q[None], angle_map)[0].tolist(), np.asarray(best_d).tolist(), refined
        )

    return Property1Result(
        m_min=results["m_min"],
        m_max=results["m_max"],
        c_C=results["c_C"],
        b_C=results["b_C"],
        b_G=results["b_G"],
        velocity_box=v.tolist(),
        homogeneity_error=homog,
        grid=grid,
    )


def _sphere_directions(n: int) -> Array:
    """n nearly uniform unit vectors on a hemisphere (||C|| is even in dphi)."""
    i = np.arange(n) + 0.5
    z = i / n  # z in (0, 1): upper hemisphere
    r = np.sqrt(1.0 - z**2)
    theta = np.pi * (1.0 + 5.0**0.5) * i
    return np.column_stack([r * np.cos(theta), r * np.sin(theta), z])


@dataclass(frozen=True)
class EigenLandscape:
    """Eigenvalues of M over the (q2, q3) box (M does not depend on q1).

    Attributes:
        q2, q3: grid axes (G,) [rad] (URDF joint angles).
        lam_min, lam_max: smallest and largest eigenvalue, (G, G) [kg m^2],
            indexed [i2, i3].
    """

    q2: Array
    q3: Array
    lam_min: Array
    lam_max: Array

    def axes_of(self, phi: ArrayLike) -> tuple[float, float]:
        """(q2, q3) [rad], the landscape's axes, of the paper's angles phi (3,) [rad]."""
        _, q2, q3 = SCORBOT_ANGLE_MAP.q_from_phi(np.asarray(phi, dtype=float))
        return float(q2), float(q3)


def eigen_landscape(
    params: PaperParameters | None = None,
    lower: ArrayLike | None = None,
    upper: ArrayLike | None = None,
    *,
    grid: int = 121,
    angle_map: AngleMap = SCORBOT_ANGLE_MAP,
) -> EigenLandscape:
    """lambda_min(M) and lambda_max(M) of eq. (18) on a grid over the joint box."""
    from assc_verify.robots.scorbot.params import JointLimits

    p = params or PaperParameters()
    lim = JointLimits()
    lo = np.asarray(lim.lower if lower is None else lower, dtype=float)
    hi = np.asarray(lim.upper if upper is None else upper, dtype=float)
    if grid < 2:
        raise OptionError("grid", grid, "must be at least 2 points per axis")
    a2, a3 = np.linspace(lo[1], hi[1], grid), np.linspace(lo[2], hi[2], grid)
    g2, g3 = np.meshgrid(a2, a3, indexing="ij")
    phi = _phi_of(np.column_stack([g2.ravel(), g3.ravel()]), angle_map)
    eig = np.linalg.eigvalsh(mass_matrix(phi, p))
    return EigenLandscape(
        a2,
        a3,
        np.asarray(eig[:, 0].reshape(grid, grid), dtype=float),
        np.asarray(eig[:, -1].reshape(grid, grid), dtype=float),
    )
