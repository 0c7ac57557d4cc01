"""Can the paper's kappas be realised by physical links?  Strictly, only on the boundary, or not at all?

The family of links that reproduce kappa1..kappa7 (the map in
:mod:`assc_verify.robots.scorbot.realisation`, with eq. 18's structural zeros) is

    S3zz = (kappa7 - kappa4)/2,  S3xx = (kappa7 + kappa4)/2,  h3x = kappa2,
    S2zz = (kappa6 - kappa3)/2,  S2xx = (kappa6 + kappa3)/2 - m3 l2^2,  h2x = kappa1 - m3 l2,
    I1 = kappa5 - (m2 + m3) le^2 - (S2xx + S2zz)/2 - S2yy - m3 l2^2/2 - (S3xx + S3zz)/2 - S3yy,

free in m3, m2, S2yy, S3yy (and link 1's mass).  Each arm link's pseudo-inertia
is PSD iff m >= 0, its diagonal second moments are >= 0 and S_xx m >= h_x^2
(Schur complement); link 1 needs I1 >= 0.  So the question reduces to one
variable: with S2yy, S3yy -> 0 and the smallest admissible m2 = h2x^2 / S2xx,
the slack I1(m3) must be >= 0 (> 0 for strict) for some m3 with
kappa2^2 / S3xx <= m3 <= (kappa6 + kappa3) / (2 l2^2).  The library scans m3
and refines the best point with a bounded scalar optimiser (scipy).

Rotor inertias: a motor on joint i behind a gear of ratio N adds N^2 J_i to
the diagonal of M in the coordinates it drives (base yaw: kappa5; shoulder:
kappa6; the belt-driven elbow: kappa7 on the forearm's absolute angle).  The
table then allows only those J_i for which the remaining link part is still
physical; the range is computed by bisection on the same test.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from assc_verify.robots.scorbot.params import PaperParameters

GEAR_RATIO = 127.7
"""Scorbot-ER gearboxes (paper Sec. 3.2)."""


@dataclass(frozen=True)
class Consistency:
    """Whether a kappa table has physical realisations, and which mass distributions it forces."""

    physically_consistent: bool
    strictly_feasible: bool
    outcome: str
    S2zz: float
    S3zz: float
    best_slack: float
    best_m3: float | None
    m3_interval: tuple[float, float]
    meaning: str

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _slack(p: Any, m3: float) -> float:
    le, l2 = p.ae, p.a2
    s3xx, s3zz = 0.5 * (p.kappa7 + p.kappa4), 0.5 * (p.kappa7 - p.kappa4)
    s2xx, s2zz = 0.5 * (p.kappa6 + p.kappa3) - m3 * l2**2, 0.5 * (p.kappa6 - p.kappa3)
    h2x = p.kappa1 - m3 * l2
    if s2xx <= 0:
        return -np.inf
    m2 = h2x**2 / s2xx
    return float(p.kappa5 - (m2 + m3) * le**2 - 0.5 * (s2xx + s2zz) - 0.5 * m3 * l2**2 - 0.5 * (s3xx + s3zz))


def _slack_many(p: Any, m3: np.ndarray) -> np.ndarray:
    """:func:`_slack` at every forearm mass of ``m3`` at once: the same operations in the same order,
    element by element (IEEE arithmetic on float64 arrays is that on Python floats), so equal to the last bit."""
    le, l2 = p.ae, p.a2
    s3xx, s3zz = 0.5 * (p.kappa7 + p.kappa4), 0.5 * (p.kappa7 - p.kappa4)
    s2xx, s2zz = 0.5 * (p.kappa6 + p.kappa3) - m3 * l2**2, 0.5 * (p.kappa6 - p.kappa3)
    h2x = p.kappa1 - m3 * l2
    ok = s2xx > 0
    m2 = np.divide(h2x * h2x, s2xx, out=np.full_like(m3, np.inf), where=ok)
    out = p.kappa5 - (m2 + m3) * le**2 - 0.5 * (s2xx + s2zz) - 0.5 * m3 * l2**2 - 0.5 * (s3xx + s3zz)
    return np.where(ok, out, -np.inf)


def consistency(params: Any, *, tol: float = 1e-12) -> Consistency:
    """Decide strict / boundary / impossible for a kappa table (any object with PaperParameters' fields)."""
    p = params
    l2 = p.a2
    s3xx, s3zz = 0.5 * (p.kappa7 + p.kappa4), 0.5 * (p.kappa7 - p.kappa4)
    s2zz = 0.5 * (p.kappa6 - p.kappa3)
    scale = max(abs(p.kappa5), abs(p.kappa6), abs(p.kappa7), 1e-300)
    lo = p.kappa2**2 / s3xx if s3xx > 0 else np.inf
    hi = 0.5 * (p.kappa6 + p.kappa3) / l2**2
    best, best_m3 = -np.inf, None
    if lo < hi:
        grid = np.linspace(lo, hi, 2001)[1:-1]
        vals = _slack_many(p, grid)
        k = int(np.argmax(vals))
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        res = minimize_scalar(lambda m: -_slack(p, m), bounds=(a, b), method="bounded", options={"xatol": 1e-15})
        best, best_m3 = (-res.fun, float(res.x)) if -res.fun > vals[k] else (float(vals[k]), float(grid[k]))
    zz = min(s2zz, s3zz)
    if zz < -tol * scale or best < -tol * scale or lo >= hi:
        outcome = "impossible"
        why = []
        if s2zz < -tol * scale:
            why.append(f"kappa6 < kappa3 asks the upper arm for a negative second moment S2zz = {s2zz:.3g} kg m^2")
        if s3zz < -tol * scale:
            why.append(f"kappa7 < kappa4 asks the forearm for a negative second moment S3zz = {s3zz:.3g} kg m^2")
        if lo >= hi:
            why.append("no forearm mass satisfies both S3xx m3 >= kappa2^2 and S2xx > 0")
        elif best < -tol * scale:
            why.append(f"kappa5 is too small: the base body would need a negative yaw inertia ({best:.3g} kg m^2)")
        meaning = "; ".join(why)
    elif zz <= tol * scale or best <= tol * scale:
        outcome = "boundary only"
        parts = []
        if abs(s2zz) <= tol * scale:
            parts.append("the upper arm's mass must lie in the plane of its axis and the pitch axis (kappa3 = kappa6)")
        if abs(s3zz) <= tol * scale:
            parts.append("the forearm's mass must lie in the plane of its axis and the pitch axis (kappa4 = kappa7)")
        if best <= tol * scale:
            parts.append("the base body's yaw inertia must vanish")
        meaning = "; ".join(parts) + ": possible only for degenerate (lower-dimensional) bodies"
    else:
        outcome = "strictly feasible"
        meaning = "solid links with positive-definite pseudo-inertias reproduce the table"
    return Consistency(
        physically_consistent=outcome != "impossible",
        strictly_feasible=outcome == "strictly feasible",
        outcome=outcome,
        S2zz=float(s2zz),
        S3zz=float(s3zz),
        best_slack=float(best),
        best_m3=best_m3,
        m3_interval=(float(lo), float(hi)),
        meaning=meaning,
    )


def rotor_inertia_range(params: PaperParameters | None = None, gear_ratio: float = GEAR_RATIO) -> dict[str, Any]:
    """Largest rotor inertia J_i [kg m^2] per motor for which the table stays physically consistent.

    Each motor's reflected inertia N^2 J_i is taken out of its kappa (5, 6, 7), one motor at a time, and
    the largest J_i that keeps :func:`consistency` from ``impossible`` is found by bisection.
    """
    p = params or PaperParameters()
    out: dict[str, Any] = {"gear_ratio": gear_ratio}
    for joint, key in (("base_yaw", "kappa5"), ("shoulder", "kappa6"), ("elbow", "kappa7")):
        k0 = getattr(p, key)

        def ok(r: float, key: str = key, k0: float = k0) -> bool:
            q = dataclasses.replace(p, **{key: max(k0 - r, 1e-300)}) if r < k0 else None
            return q is not None and consistency(q).physically_consistent

        lo, hi = 0.0, k0
        if not ok(0.0):
            out[joint] = {"max_reflected_kg_m2": None, "max_rotor_kg_m2": None}
            continue
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        out[joint] = {"max_reflected_kg_m2": lo, "max_rotor_kg_m2": lo / gear_ratio**2}
    return out


def validate_params(
    params: PaperParameters | None = None,
    *,
    samples: int = 200,
    seed: int = 0,
    robot: Any = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """The paper's table judged: regressor fit, physical consistency of the whole family, links inside
    envelopes of the Scorbot's size (with and without rotor inertias), and the rotor inertias allowed.

    ``robot``: the robot whose URDF the regressor fit uses (default :func:`assc_verify.robots.scorbot.robot.scorbot`).
    ``workers``: processes that share the envelope fits' seeded IPOPT starts (default: the cores, at most
    2; 1 solves them all in this process); the result does not depend on it.
    """
    from assc_verify._check import integer, require_type
    from assc_verify._workers import WorkerPool, default_workers
    from assc_verify.robot import require_robot
    from assc_verify.robots.scorbot.envelope import Envelope, closest_table, smallest_envelope
    from assc_verify.robots.scorbot.identify import regressor_fit
    from assc_verify.robots.scorbot.robot import scorbot

    if params is not None:
        require_type("params", params, PaperParameters)
    integer("samples", samples, 4, 100_000, "the regressor holds 3 x 30 numbers per sample; more adds nothing")
    integer("seed", seed, 0)
    if workers is not None:
        integer("workers", workers, 1, 64)
    p = params or PaperParameters()
    robot = scorbot() if robot is None else require_robot(robot)
    fit = regressor_fit(robot.rigid_body, p, samples=samples, seed=seed, angle_map=robot.angle_map)
    c = consistency(p)
    env = Envelope()
    with WorkerPool(default_workers() if workers is None else workers) as pool:
        inside = closest_table(p, env, seed=seed, pool=pool)
        with_rotors = closest_table(p, env, rotors=True, seed=seed, pool=pool)
        smallest = smallest_envelope(p, env, at_scale_one=inside if seed == 0 else None, pool=pool)
    return {
        "regressor_residual": fit.residual,
        "rank": fit.rank,
        "n_parameters": fit.n_parameters,
        "base_parameters": dict(zip(fit.base_columns, fit.base_parameters, strict=True)),
        "kappa_map": {"rows": fit.base_columns, "matrix": fit.kappa_map, "residual": fit.kappa_map_residual},
        "physically_consistent": c.physically_consistent,
        "strictly_feasible": c.strictly_feasible,
        "consistency": c.to_dict(),
        "rotor_inertia_range": rotor_inertia_range(p),
        "envelope_feasible": inside.feasible,
        "envelope": inside.envelope,
        "closest_kappa": inside.closest_kappa,
        "kappa_mismatch": inside.kappa_mismatch,
        "smallest_envelope": smallest,
        "envelope_with_rotors": with_rotors.to_dict(),
    }
