"""Can links whose mass stays inside boxes of the Scorbot's size reproduce the kappas?

Each moving link is a set of point masses (non-negative masses, positions
inside the link's box): a parameterisation that is physically consistent by
construction, and dense (any rigid body inside a convex box has the moments
of some such set).  Link frames are those of the URDF: x along the link,
y on the pitch axis.  Boxes (``assumed`` defaults from the Scorbot-ER
geometry): upper arm and forearm x in [-extension, length], |y|, |z| <= radius;
the base body |x|, |y| <= base_radius.

CasADi and IPOPT minimise the relative mismatch sum ((kappa(theta) - kappa*) / kappa*)^2
subject to eq. (18)'s structural zeros (first moments off the axis and products
of inertia vanish), from several seeded starts.  Optionally reflected rotor
inertias r_i >= 0 are added to kappa5, kappa6, kappa7 (motors behind the
127.7:1 gears).  The smallest envelope is found by bisection on a common
scale factor of the radii and the extension behind the joint.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from assc_verify import interrupt
from assc_verify._workers import WorkerPool
from assc_verify.params import Plausible, param_field, register_bundle, validate_bundle
from assc_verify.robots.scorbot.params import PaperParameters

_OPTS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 3000, "ipopt.tol": 1e-12}


@dataclass(frozen=True)
class Envelope:
    """Bounding boxes of the links (link frames) [m]."""

    radius: float = param_field(
        0.05,
        "m",
        "assumed",
        "Scorbot-ER arm cross-section; docs/assumptions.md#envelopes",
        "half-width of the arm links",
        plausible=Plausible(0.03, 0.08, "linear", "the arm's housings, from slim to generous"),
    )
    extension: float = param_field(
        0.05,
        "m",
        "assumed",
        "motor and belt housings; docs/assumptions.md#envelopes",
        "extent behind each joint",
        plausible=Plausible(0.02, 0.1, "linear", "motor and belt housings behind the joints"),
    )
    base_radius: float = param_field(
        0.1,
        "m",
        "assumed",
        "Scorbot-ER base; docs/assumptions.md#envelopes",
        "half-width of the rotating body",
        plausible=Plausible(0.06, 0.15, "linear", "the rotating body's housing"),
    )
    points: float = param_field(
        6,
        "1",
        "assumed",
        "docs/assumptions.md#envelopes",
        "point masses per link",
        plausible=Plausible(4, 12, "linear", "a numerical setting of the envelope search", swept=False),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)

    def scaled(self, s: float) -> Envelope:
        return dataclasses.replace(
            self, radius=s * self.radius, extension=s * self.extension, base_radius=s * self.base_radius
        )


@dataclass(frozen=True)
class EnvelopeFit:
    """The closest table links inside the boxes can produce."""

    feasible: bool
    closest_kappa: list[float]
    kappa_mismatch: list[float]
    objective: float
    rotor_reflected: list[float] | None
    envelope: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _kappas(params: PaperParameters, env: Envelope, rotors: bool) -> tuple[ca.SX, ca.SX, ca.SX, ca.DM, list[Any]]:
    k = int(env.points)
    le, l2 = params.ae, params.a2
    w = ca.SX.sym("w", 3 * k * 4 + (3 if rotors else 0))
    lo, hi = [], []
    links = []
    idx = 0
    for link in range(3):
        m = w[idx : idx + k]
        P = ca.reshape(w[idx + k : idx + 4 * k], k, 3)
        idx += 4 * k
        links.append((m, P))
        length = params.a2 if link == 1 else params.a3
        lo += [0.0] * k
        hi += [1e3] * k
        if link == 0:
            lo += [-env.base_radius] * k + [-env.base_radius] * k + [-1.0] * k
            hi += [env.base_radius] * k + [env.base_radius] * k + [1.0] * k
        else:
            lo += [-env.extension] * k + [-env.radius] * k + [-env.radius] * k
            hi += [length] * k + [env.radius] * k + [env.radius] * k
    r = w[idx:] if rotors else ca.SX.zeros(3)
    if rotors:
        lo += [0.0] * 3
        hi += [1.0] * 3

    def moments(m: ca.SX, P: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        return ca.sum1(m), ca.mtimes(P.T, m), ca.mtimes(P.T, P * ca.repmat(m, 1, 3))

    (m1, P1), (m2_, P2), (m3_, P3) = links
    I1 = ca.dot(m1, P1[:, 0] ** 2 + P1[:, 1] ** 2)
    m2, h2, S2 = moments(m2_, P2)
    m3, h3, S3 = moments(m3_, P3)
    kap = [
        h2[0] + m3 * l2,
        h3[0],
        S2[0, 0] - S2[2, 2] + m3 * l2**2,
        S3[0, 0] - S3[2, 2],
        I1 + (m2 + m3) * le**2 + 0.5 * (S2[0, 0] + S2[2, 2]) + S2[1, 1] + 0.5 * m3 * l2**2
        + 0.5 * (S3[0, 0] + S3[2, 2]) + S3[1, 1] + r[0],
        S2[0, 0] + S2[2, 2] + m3 * l2**2 + r[1],
        S3[0, 0] + S3[2, 2] + r[2],
    ]  # fmt: skip
    structure = ca.vertcat(h2[2], h3[1], h3[2], S2[0, 1], S2[0, 2], S2[1, 2], S3[0, 1], S3[0, 2], S3[1, 2])
    return w, ca.vertcat(*kap), structure, ca.DM(lo), [ca.DM(hi), r]


_SOLVERS: dict[tuple[Any, ...], tuple[ca.Function, ca.Function]] = {}


def _solver(p: PaperParameters, points: int, rotors: bool) -> tuple[ca.Function, ca.Function]:
    """The envelope NLP and the function (w) -> (kappa, structure, rotors), built once per table, number
    of point masses and rotor option: the envelope's size enters only through the bounds, so the bisection
    of :func:`smallest_envelope` solves one NLP with different bounds instead of building sixteen."""
    key = (p, points, rotors)
    if key not in _SOLVERS:
        w, kap, structure, _, (_, r) = _kappas(p, dataclasses.replace(Envelope(), points=points), rotors)
        target = ca.DM(p.kappa()[:7])
        rel = (kap - target) / target
        solver = ca.nlpsol("envelope", "ipopt", {"x": w, "f": ca.sumsqr(rel), "g": structure}, _OPTS)  # type: ignore[arg-type]
        _SOLVERS[key] = (solver, ca.Function("k", [w], [kap, structure, r]))
    return _SOLVERS[key]


def _start(
    key: tuple[PaperParameters, int, bool], x0: np.ndarray, lbw: np.ndarray, ubw: np.ndarray
) -> tuple[float, np.ndarray]:
    """One seeded start of the envelope NLP (in this process or a worker): (objective, solution)."""
    solver, _ = _solver(*key)
    sol, _ = interrupt.solve(solver, x0=x0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0)
    return float(sol["f"]), np.asarray(sol["x"]).ravel()


def _certifies(mismatch: np.ndarray, structure: np.ndarray, feasible_tol: float) -> bool:
    """Whether a solution realises the table: every kappa within ``feasible_tol`` (relative) and eq. (18)'s
    structural zeros to 1e-9."""
    return bool(np.abs(mismatch).max() <= feasible_tol and np.abs(structure).max() <= 1e-9)


def _starts(p: PaperParameters, env: Envelope, rotors: bool, starts: int, seed: int) -> list[tuple[Any, ...]]:
    """The arguments of :func:`_start` for each seeded start."""
    _, _, _, lbw, (ubw, _) = _kappas(p, env, rotors)
    key = (p, int(env.points), rotors)
    rng = np.random.default_rng(seed)
    lb, ub = np.asarray(lbw).ravel(), np.asarray(ubw).ravel()
    lo, hi = lb, np.minimum(ub, 0.5)
    return [(key, rng.uniform(lo, hi), lb, ub) for _ in range(starts)]


def realisable(
    params: PaperParameters | None = None,
    envelope: Envelope | None = None,
    *,
    starts: int = 6,
    seed: int = 0,
    feasible_tol: float = 1e-6,
    pool: WorkerPool | None = None,
) -> bool:
    """Whether one of the seeded starts of :func:`closest_table` (the same starts) realises the table.

    True is a certificate.  The starts stop at the first realisation, so a realisable envelope costs one or
    two solves instead of all of them; False means none of the starts reached one.  :func:`closest_table`
    judges only the start with the smallest objective; the two answers differ only when that start misses
    the tolerance and another one meets it, and then this one is right.
    """
    p = params or PaperParameters()
    env = envelope or Envelope()
    calls = _starts(p, env, False, starts, seed)
    if not calls:
        return False
    _, fk = _solver(*calls[0][0])
    kappa = p.kappa()[:7]

    def certifies(result: tuple[float, np.ndarray]) -> bool:
        k_val, s_val, _ = (np.asarray(v).ravel() for v in fk(result[1]))
        return _certifies((k_val - kappa) / kappa, s_val, feasible_tol)

    return (pool or WorkerPool(1)).first(_start, calls, certifies) is not None


def closest_table(
    params: PaperParameters | None = None,
    envelope: Envelope | None = None,
    *,
    rotors: bool = False,
    starts: int = 6,
    seed: int = 0,
    feasible_tol: float = 1e-6,
    pool: WorkerPool | None = None,
) -> EnvelopeFit:
    """The table links inside the envelope come closest to (relative mismatch per kappa).

    ``feasible`` is a certificate when True (a realisation was found); False means no start reached one.
    ``pool``: worker processes that share the starts (the same starts and the same result as without).
    """
    p = params or PaperParameters()
    env = envelope or Envelope()
    calls = _starts(p, env, rotors, starts, seed)
    _, fk = _solver(p, int(env.points), rotors)
    solved = (pool or WorkerPool(1)).map(_start, *zip(*calls, strict=True)) if calls else []
    best = None
    for f, x in solved:  # the first of the smallest objectives, in the order of the starts
        if best is None or f < best[0]:
            best = (f, x)
    assert best is not None
    k_val, s_val, r_val = (np.asarray(v).ravel() for v in fk(best[1]))
    mism = (k_val - p.kappa()[:7]) / p.kappa()[:7]
    ok = _certifies(mism, s_val, feasible_tol)
    return EnvelopeFit(
        feasible=ok,
        closest_kappa=k_val.tolist(),
        kappa_mismatch=mism.tolist(),
        objective=best[0],
        rotor_reflected=r_val.tolist() if rotors else None,
        envelope={f.name: float(getattr(env, f.name)) for f in dataclasses.fields(env)},
    )


def smallest_envelope(
    params: PaperParameters | None = None,
    envelope: Envelope | None = None,
    *,
    max_scale: float = 64.0,
    steps: int = 12,
    at_scale_one: EnvelopeFit | None = None,
    pool: WorkerPool | None = None,
) -> dict[str, Any]:
    """The smallest common scale of radii and extension at which the table becomes realisable.

    Doubling from 1 until a realisation is found, then bisection (geometric) between the last two scales;
    a scale is realisable when one of the seeded starts realises the table (:func:`realisable`).  A
    feasible scale carries a certificate (the point masses IPOPT found); an infeasible one only means no
    start converged to a realisation, which is evidence, not proof.  ``at_scale_one``: the fit at the
    envelope itself, if the caller already has it.  ``pool``: worker processes for each fit's starts.
    """
    env = envelope or Envelope()
    if at_scale_one.feasible if at_scale_one is not None else realisable(params, env, pool=pool):
        return {"scale": 1.0, "envelope": dataclasses.asdict(env)}
    lo, hi = 1.0, 2.0
    while not realisable(params, env.scaled(hi), pool=pool):
        lo, hi = hi, 2.0 * hi
        if hi > max_scale:
            return {"scale": None, "envelope": None, "note": f"no realisation found up to {max_scale:g} x the envelope"}
    for _ in range(steps):
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if realisable(params, env.scaled(mid), pool=pool) else (mid, hi)
    return {"scale": hi, "envelope": dataclasses.asdict(env.scaled(hi))}


register_bundle("envelope", Envelope, "link envelope", rank=65, table=False)
