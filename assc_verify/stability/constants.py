"""The constants of the UUB argument (Sec. 2.4): W, Wm, eps_m, b_d, beta, eta1, eta2.

Operating domain (``assumed``, a parameter): the tube around the paper's
reference that a converged run stays in, t in [0, 50] s, |e_i| <= e_max and
|de_i| <= de_max.  The ideal weights W are the least-squares fit of
psi(x) by W^T h(x) over a seeded sample of that domain (eq. 5 leaves W
undefined otherwise); Wm = ||W||_F; eps_m is the largest ||psi - W^T h|| over
the domain, found on the sample and then by a bounded local search
(scipy's Powell method) from the worst samples; b_d bounds ||tau_d|| for the
scenario's disturbance model.  Then, as the proof needs them,
beta = eps_m + b_d, eta1 = k Wm^2 / (4 lambda_min(K)) (16) and eta2 = Wm (17);
and the range of beta the fuzzy system actually delivers.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from assc_verify.errors import ArgumentTypeError, OptionError
from assc_verify.params import Plausible, param_field, register_bundle, validate_bundle
from assc_verify.simulation.scenario import Scenario
from assc_verify.stability.lyapunov import ClosedLoop

Array = NDArray[np.float64]


E_MAX_LIMIT = float(np.pi)
"""Largest |e_i| bound [rad] of an operating domain."""
DE_MAX_LIMIT = 20.0
"""Largest |de_i| bound [rad/s] of an operating domain."""


@dataclass(frozen=True)
class Domain:
    """Where eps_m is claimed to hold: the tube around the reference after convergence."""

    e_max: float = param_field(
        0.02,
        "rad",
        "assumed",
        "converged runs stay within ~1e-3; docs/assumptions.md#stability-domain",
        "|e_i| bound",
        plausible=Plausible(0.005, 0.05, "log", "five to fifty times the converged errors of about 1e-3 rad"),
    )
    de_max: float = param_field(
        0.2,
        "rad/s",
        "assumed",
        "converged runs; docs/assumptions.md#stability-domain",
        "|de_i| bound",
        plausible=Plausible(0.05, 0.5, "log", "five to fifty times the converged rate errors of about 1e-2 rad/s"),
    )
    t_max: float = param_field(50.0, "s", "paper", "Sec. 3.1", "the reference's time span")
    samples: float = param_field(
        20000,
        "1",
        "assumed",
        "docs/assumptions.md#stability-domain",
        "seeded samples for the fit and the search",
        plausible=Plausible(5000, 50000, "log", "a numerical setting of the fit", swept=False),
    )
    fit_rcond: float = param_field(
        1e-4,
        "1",
        "assumed",
        "cond(H) ~ 1e16; docs/assumptions.md#stability-domain",
        "singular values below this x the largest are cut from the fit",
        plausible=Plausible(1e-6, 1e-2, "log", "a numerical setting of the fit", swept=False),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)
        for name, top, unit, why in (
            ("e_max", E_MAX_LIMIT, "rad", "half a turn of error; past it the tube wraps around"),
            ("de_max", DE_MAX_LIMIT, "rad/s", "ten times the assumed rate limit of 2 rad/s"),
        ):
            v = getattr(self, name)
            if not 0 < v <= top:
                raise OptionError(name, v, f"must be in (0, {top:g}] {unit} ({why})")

    def sample(self, n: int, rng: np.random.Generator, joints: int = 3) -> tuple[Array, Array, Array]:
        """n points (t, e, de) uniformly in the domain of a robot with ``joints`` joints."""
        t = rng.uniform(0.0, self.t_max, n)
        e = rng.uniform(-self.e_max, self.e_max, (n, joints))
        de = rng.uniform(-self.de_max, self.de_max, (n, joints))
        return t, e, de

    def bounds(self, joints: int = 3) -> tuple[Array, Array]:
        """Lower and upper ends of (t, e, de), two (2 joints + 1)-vectors: the box the local search keeps to."""
        lo = np.concatenate([[0.0], -self.e_max * np.ones(joints), -self.de_max * np.ones(joints)])
        hi = np.concatenate([[self.t_max], self.e_max * np.ones(joints), self.de_max * np.ones(joints)])
        return lo, hi

    def clip(self, y: Array) -> tuple[float, Array, Array]:
        """(t, e, de) from a (2 joints + 1)-vector, clipped into the domain."""
        j = (len(y) - 1) // 2
        t = float(np.clip(y[0], 0.0, self.t_max))
        return t, np.clip(y[1 : 1 + j], -self.e_max, self.e_max), np.clip(y[1 + j :], -self.de_max, self.de_max)


@dataclass(frozen=True)
class UUBConstants:
    """The constants and where eps_m is attained.

    ``search_from`` holds the sampled residuals ||psi - W^T h|| the local searches start from (the
    largest ones, in decreasing order) and ``search_found`` what each search reached; eps_m is the
    largest of the sampled maximum and those.
    """

    W: list[float]
    Wm: float
    eps_m: float
    eps_m_sample: float
    eps_m_at: dict[str, Any]
    fit_rms: float
    psi_rms: float
    basis_condition: float
    basis_rank: int
    b_d: float
    beta_proof: float
    beta_range: tuple[float, float]
    lambda_min_K: float
    eta1: float
    eta2: float
    domain: dict[str, float]
    seed: int
    search_starts: int = 0
    search_from: list[float] = field(default_factory=list)
    search_found: list[float] = field(default_factory=list)
    W_array: Array | None = field(repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        if self.W_array is None:  # rebuilt from to_dict(): the array view of W
            object.__setattr__(self, "W_array", np.asarray(self.W, dtype=float))

    def to_dict(self) -> dict[str, Any]:
        """The constants as results.json writes them (every field but the weights' array)."""
        d = asdict(self)
        d.pop("W_array")
        return d

    def domain_spec(self) -> Domain:
        """The operating domain these constants were computed on."""
        return Domain(**self.domain)


def disturbance_bound(scenario: Scenario, n: int) -> float:
    """b_d with ||tau_d|| <= b_d (2-norm over the n joints) for the scenario's model [N m]."""
    if scenario.disturbance == "none":
        return 0.0
    return float(scenario.disturbance_amplitude * np.sqrt(float(n)))


def uub_constants(
    loop: ClosedLoop,
    domain: Domain | None = None,
    scenario: Scenario | None = None,
    *,
    seed: int = 0,
    search_starts: int = 5,
) -> UUBConstants:
    """Compute W, Wm, eps_m, b_d, beta and eta1, eta2 (see the module docstring)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise OptionError("seed", seed, "must be an integer >= 0")
    if isinstance(search_starts, bool) or not isinstance(search_starts, int) or search_starts < 0:
        raise OptionError("search_starts", search_starts, "must be an integer >= 0")
    if not isinstance(loop, ClosedLoop):
        raise ArgumentTypeError("loop", loop, "a ClosedLoop (stability.ClosedLoop(robot=...))")
    cl = loop
    dom = domain or Domain()
    sc = scenario or Scenario()
    rng = np.random.default_rng(seed)
    n, joints = int(dom.samples), cl.n
    t, e, de = dom.sample(n, rng, joints)
    no_weights = np.zeros(cl.nw)
    out = cl.evaluate(t, e, de, no_weights, np.zeros((n, joints)), no_weights, beta=0.0, Wm=0.0)
    H, Psi = out["h"], out["psi"]
    # The broadcast-centre activations are nearly collinear over the domain (cond(H) ~ 1e16): the plain
    # least-squares W is huge and cancels itself. The ideal W is the minimum-norm fit on the singular
    # directions above fit_rcond (its residual is within a fraction of a percent of the best one).
    sv = np.linalg.svd(H, compute_uv=False)
    Wmat, *_ = np.linalg.lstsq(H, Psi, rcond=dom.fit_rcond)  # (centres, joints)
    W = np.asarray(Wmat.reshape(-1, order="F"), dtype=float)
    resid = np.linalg.norm(Psi - H @ Wmat, axis=1)
    eps_sample = float(resid.max())

    def neg_eps(y: Array) -> float:
        tt, ee, dd = dom.clip(y)
        r = cl.evaluate(np.array([tt]), ee[None], dd[None], no_weights, np.zeros((1, joints)), W, beta=0.0)
        return -float(np.linalg.norm(r["eps"]))

    best = eps_sample
    k = int(np.argmax(resid))
    best_at = (float(t[k]), e[k], de[k])
    lo, hi = dom.bounds(joints)
    starts = np.argsort(resid)[::-1][:search_starts]  # the worst samples first
    found = []
    for idx in starts:
        y0 = np.concatenate([[t[idx]], e[idx], de[idx]])
        sol = minimize(neg_eps, y0, method="Powell", bounds=list(zip(lo, hi, strict=True)), options={"maxiter": 2000})
        val = -neg_eps(sol.x)
        found.append(val)
        if val > best:
            best = val
            tt, ee, dd = dom.clip(sol.x)
            best_at = (tt, ee, dd)
    b_d = disturbance_bound(sc, joints)
    g = cl.controller.gains
    lam = float(g.K)  # K = K I
    Wm = float(np.linalg.norm(W))
    return UUBConstants(
        W=W.tolist(),
        Wm=Wm,
        eps_m=float(best),
        eps_m_sample=eps_sample,
        eps_m_at={"t": best_at[0], "e": np.asarray(best_at[1]).tolist(), "de": np.asarray(best_at[2]).tolist()},
        fit_rms=float(np.sqrt(np.mean(resid**2))),
        psi_rms=float(np.sqrt(np.mean(np.sum(Psi**2, axis=1)))),
        basis_condition=float(sv[0] / sv[-1]),
        basis_rank=int(np.sum(sv > dom.fit_rcond * sv[0])),
        b_d=b_d,
        beta_proof=float(best + b_d),
        beta_range=cl.controller.fuzzy.beta_range(g.K2),
        lambda_min_K=lam,
        eta1=g.k * Wm**2 / (4.0 * lam),
        eta2=Wm,
        domain={k: float(getattr(dom, k)) for k in ("e_max", "de_max", "t_max", "samples", "fit_rcond")},
        seed=seed,
        search_starts=int(search_starts),
        search_from=[float(resid[i]) for i in starts],
        search_found=[float(v) for v in found],
        W_array=W,
    )


register_bundle("domain", Domain, "stability domain", rank=60)
