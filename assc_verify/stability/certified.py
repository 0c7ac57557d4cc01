"""The UUB argument of Sec. 2.4 certified: sound bounds of its constants, the corrected bound, and a box of
counterexamples, by interval branch and bound (:mod:`assc_verify.certify`).

What is certified, over the operating domain D (t in [0, t_max], |e_i| <= e_max, |de_i| <= de_max, any W_hat,
|tau_d,i| <= the disturbance amplitude), on the paper's robot and its eq. (18) model with the fitted ideal
weights W (:func:`~assc_verify.stability.constants.uub_constants`):

1. **eps_m**: sup ||psi - W^T h|| over the 7-dimensional (t, e, de) box, as [found, certified]
   (:func:`certify_eps`): branch and bound on the norm bound of :mod:`assc_verify.certify.norm`, whose
   mean-value form lifts the Coulomb friction's sign (:mod:`assc_verify.certify.interval`).  The search splits t
   in units of :data:`T_SPLIT` and the tube's sides in units of twice their half-widths, so that it resolves
   the reference in time before it cuts the tube.
2. **The skew-symmetry slack**: sup ||N + N^T||_F with N = dM/dt - 2C along the domain (:func:`skew_bound`).
   The proof uses s^T N s = 0; the certificate does not assume it and carries s^T N s / 2 <= n_S ||s||^2 / 4.
3. **beta's floor** for the fuzzy gain: the smallest value of the lookup table the law interpolates, K2 times its
   smallest knot (:func:`fuzzy_floor`; a linear interpolant lies between its knots).  This certifies the gain the
   controller computes, not the exact fuzzy centroid the table samples.
4. **The chain.**  Along the exact closed loop,
   dL/dt = -K ||s||^2 + s^T (eps + tau_d - beta sgn(s)) + k ||s|| tr(W~^T (W - W~)) + s^T N s / 2
   (the algebra of eqs. (1), (3), (4), (9), (11), (12); it is checked at random states by
   :func:`~assc_verify.stability.search.derivation_checks`).  With Cauchy-Schwarz, ||s||_1 >= ||s||_2 and the
   completed square,
   dL/dt <= -||s|| ((K - n_S / 4) ||s|| - max(0, eps_m + b_d - beta_min) + k (||W~|| - Wm/2)^2 - k Wm^2 / 4),
   so dL/dt < 0 wherever ||s|| > eta1' = (k Wm^2 / 4 + max(0, eps_m + b_d - beta_min)) / (K - n_S / 4), and
   wherever s != 0 and ||W~||_F > eta2' = Wm / 2 + sqrt(Wm^2 / 4 + max(0, eps_m + b_d - beta_min) / k).  With
   the certified eps_m, n_S and beta_min, and the arithmetic done on arb balls (each bound rounded up), eta1'
   and eta2' are certified, for the proof's beta (any constant beta >= the certified eps_m + b_d) and for the
   fuzzy beta.

Why the chain and not a branch and bound on the exact dL/dt: the state has 7 + 21 + 3 = 31 dimensions (t, e,
de, the 21 weights, tau_d); halving each side once is 2^31 boxes.  The chain's only model-dependent steps are
the three constants above, which live on the 7-dimensional (t, e, de) box.  The exact dL/dt is used where a box
is enough: :func:`counterexample_box` certifies a box of states around a searched counterexample (from
:func:`~assc_verify.stability.search.find_counterexample`) on which dL/dt > 0 and ||s|| > the paper's eta1,
for the fuzzy gain, whose value over the box is enclosed through the table.

What the certificate assumes: the domain, the model (eq. (18), nominal parameters), the disturbance bound
||tau_d|| <= b_d, the fitted W.  It does not cover states outside the tube, another W, or the exact centroid of
the fuzzy system (the table the law interpolates is what is certified).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify.certify.bnb import BoundResult
from assc_verify.certify.interval import (
    IntervalFunction,
    OperationUse,
    bounds,
    interval,
    merge_operations,
    operations_used,
)
from assc_verify.certify.norm import maximise_norm
from assc_verify.errors import OptionError
from assc_verify.robot import Robot
from assc_verify.stability.constants import UUBConstants, uub_constants
from assc_verify.stability.lyapunov import OUTPUTS, ClosedLoop, mass_rate
from assc_verify.stability.search import Counterexample, corrected_eta1

Array = NDArray[np.float64]

T_SPLIT = 1.0
"""The unit of t [s] for the choice of the side to split (the tube's sides: twice their half-widths)."""
EPS_BOXES = 8000
"""Default box budget of :func:`certify_eps` (about 50 s on one core)."""
SKEW_BOXES = 400
"""Box budget of :func:`skew_bound`."""
SKEW_ATOL = 1e-3
"""Stop :func:`skew_bound` once its bound is below this [kg m^2/s]: a thousandth of the 25 N m s/rad gain."""


def _checked_budget(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise OptionError(name, value, "must be an integer >= 1")
    return value


def _split_scale(lo: Array, hi: Array) -> Array:
    return np.concatenate([[T_SPLIT], hi[1:] - lo[1:]])


def _tube(loop: ClosedLoop, y: Any) -> tuple[Any, Any]:
    """(phi, dphi) along the tube: the reference minus (e, de), for y = (t, e, de)."""
    n = loop.n
    phid, dphid, _ = loop.reference.function()(y[0], ca.DM(loop.reference.vector()))
    return phid - y[1 : 1 + n], dphid - y[1 + n :]


def eps_function(loop: ClosedLoop, W: Any) -> ca.Function:
    """eps = psi - W^T h as an SX function of y = (t, e, de) (the closed loop's own expression, other inputs 0)."""
    n = loop.n
    y = ca.SX.sym("y", 2 * n + 1)
    out = loop._fn(y[0], y[1 : 1 + n], y[1 + n :], ca.DM.zeros(loop.nw), ca.DM.zeros(n), ca.DM(W), 0, 0)
    return ca.Function("eps", [y], [out[OUTPUTS.index("eps")]])


def skew_function(loop: ClosedLoop) -> ca.Function:
    """The entries of N + N^T, N = dM/dt - 2C, along the tube, as an SX function of y = (t, e, de)."""
    n = loop.n
    model = loop.robot.dynamics
    theta = ca.DM(model.nominal)
    y = ca.SX.sym("y", 2 * n + 1)
    phi, dphi = _tube(loop, y)
    N = mass_rate(model, phi, dphi, theta) - 2 * model.casadi_terms(phi, dphi, theta).C
    return ca.Function("skew", [y], [ca.vec(N + N.T)])


def _domain_box(c: UUBConstants, t_range: tuple[float, float] | None, n: int) -> tuple[Array, Array]:
    lo, hi = c.domain_spec().bounds(n)
    if t_range is not None:
        a, b = (float(v) for v in t_range)
        if not (0.0 <= a < b <= hi[0]):
            raise OptionError("t_range", t_range, f"must be a sub-interval of [0, {hi[0]:g}] s with lower < upper")
        lo[0], hi[0] = a, b
    return lo, hi


def certify_eps(
    loop: ClosedLoop,
    constants: UUBConstants | None = None,
    *,
    t_range: tuple[float, float] | None = None,
    max_boxes: int = EPS_BOXES,
    rtol: float = 0.01,
    progress: bool = False,
) -> BoundResult:
    """sup ||psi - W^T h|| over the domain's (t, e, de) box, or its slice ``t_range`` [s], bracketed: ``found`` (a
    state where it is attained, certified from below) and ``bound`` (certified).  Keeps the paving (``leaves``).

    Raises:
        OptionError: a bad budget, tolerance or t slice.
    """
    _checked_budget("max_boxes", max_boxes)
    cl = loop
    c = constants or uub_constants(cl)
    lo, hi = _domain_box(c, t_range, cl.n)
    return maximise_norm(
        eps_function(cl, c.W), lo, hi, rtol=rtol, max_boxes=max_boxes, progress=progress, label="eps_m",
        split_scale=_split_scale(*c.domain_spec().bounds(cl.n)), keep_leaves=True,
    )  # fmt: skip


def certify_slice(k: int, slices: int, max_boxes: int = EPS_BOXES, *, robot: Robot) -> BoundResult:
    """eps_m's bracket over the k-th of ``slices`` equal slices of t, on ASSC's closed loop on ``robot`` and its
    default domain (one job of the report; :func:`combine` joins them)."""
    if isinstance(slices, bool) or not isinstance(slices, int) or slices < 1:
        raise OptionError("slices", slices, "must be an integer >= 1")
    if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < slices:
        raise OptionError("slice", k, f"must be an integer from 0 to {slices - 1}")
    loop = ClosedLoop(robot=robot)
    c = uub_constants(loop)
    t_max = c.domain_spec().t_max
    return certify_eps(loop, c, t_range=(k * t_max / slices, (k + 1) * t_max / slices), max_boxes=max_boxes)


def combine(parts: list[BoundResult]) -> BoundResult:
    """One bracket from searches of slices that cover the box: the largest found and the largest bound."""
    if not parts:
        raise OptionError("parts", parts, "needs at least one slice's result")
    best = max(parts, key=lambda r: r.found)
    bound = max(r.bound for r in parts)
    return BoundResult(
        "max", best.found, bound, best.argbest, abs(bound - best.found) / max(abs(bound), abs(best.found), 1e-300),
        sum(r.boxes for r in parts), sum(r.open_boxes for r in parts), all(r.converged for r in parts),
        sum(r.wall_time_s for r in parts), tuple(leaf for r in parts for leaf in r.leaves),
        merge_operations([r.operations for r in parts]),
    )  # fmt: skip


def skew_bound(loop: ClosedLoop, constants: UUBConstants | None = None) -> BoundResult:
    """sup ||N + N^T||_F along the domain's tube (N = dM/dt - 2C), bracketed; stops at :data:`SKEW_ATOL`."""
    cl = loop
    c = constants or uub_constants(cl)
    lo, hi = c.domain_spec().bounds(cl.n)
    return maximise_norm(
        skew_function(cl), lo, hi, atol=SKEW_ATOL, max_boxes=SKEW_BOXES, split_scale=_split_scale(lo, hi),
        label="skew",
    )  # fmt: skip


def fuzzy_floor(loop: ClosedLoop) -> float:
    """A certified lower bound of the fuzzy gain the law computes [N m]: K2 times the table's smallest knot, less
    the interpolation's rounding (a few units in the last place)."""
    _, knots = loop.controller.fuzzy.numpy_table()
    K2 = loop.controller.gains.K2
    low = bounds(arb(float(K2)) * arb(float(np.min(knots))))[0]
    return low - 8 * np.finfo(float).eps * abs(low)


def _table_range(loop: ClosedLoop, u_lo: float, u_hi: float) -> arb:
    """The fuzzy gain over u in [u_lo, u_hi] (clipped to [0, 1]): the linear interpolant's values at the ends and
    its knots inside, times K2, as a ball."""
    u, c = loop.controller.fuzzy.numpy_table()
    a, b = min(max(u_lo, 0.0), 1.0), min(max(u_hi, 0.0), 1.0)

    def at(x: float) -> arb:
        k = min(int(np.searchsorted(u, x, side="right")) - 1, len(u) - 2)
        k = max(k, 0)
        w = (arb(x) - arb(float(u[k]))) / (arb(float(u[k + 1])) - arb(float(u[k])))
        return arb(float(c[k])) + w * (arb(float(c[k + 1])) - arb(float(c[k])))

    vals = [at(a), at(b)] + [arb(float(v)) for v in c[(u > a) & (u < b)]]
    lo, hi = min(bounds(v)[0] for v in vals), max(bounds(v)[1] for v in vals)
    K2 = arb(float(loop.controller.gains.K2))
    out = K2 * interval(lo, hi)
    lo2, hi2 = bounds(out)
    return interval(lo2 - 8 * np.finfo(float).eps * abs(lo2), hi2 + 8 * np.finfo(float).eps * abs(hi2))


@dataclass(frozen=True)
class CounterBox:
    """A box of states on which dL/dt > 0 (at least half its value at the search's state) and ||s|| > eta1,
    certified.

    Attributes:
        lower, upper: the box, over x = (t, e, de, W_hat, tau_d) [s, rad, rad/s, 1, N m].
        dLdt: the certified enclosure of dL/dt over the box (lower > 0).
        s_norm: the certified enclosure of ||s|| over the box (lower > eta1).
        Wt_norm: the enclosure of ||W~||_F over the box.
        beta: the enclosure of the gain over the box [N m].
        radius: the box's size as a fraction of the domain's scales (the largest certified in the bisection).
        eta1: the threshold the box lies above.
        operations: the operations of dL/dt and ||s|| and how each was enclosed (the certificate's assumptions).
    """

    lower: list[float]
    upper: list[float]
    dLdt: tuple[float, float]
    s_norm: tuple[float, float]
    Wt_norm: tuple[float, float]
    beta: tuple[float, float]
    radius: float
    eta1: float
    operations: tuple[OperationUse, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "lower": self.lower,
            "upper": self.upper,
            "dLdt": list(self.dLdt),
            "s_norm": list(self.s_norm),
            "Wt_norm": list(self.Wt_norm),
            "beta": list(self.beta),
            "radius": self.radius,
            "eta1": self.eta1,
            "operations": [u.to_dict() for u in self.operations],
        }


def counterexample_box(
    loop: ClosedLoop,
    c: UUBConstants,
    ce: Counterexample,
    *,
    eta1: float,
    beta: float | None = None,
    amplitude: float = 0.5,
    steps: int = 40,
) -> CounterBox | None:
    """The largest box around the counterexample ``ce`` (a bisection on its size, log scale, from 1e-9 to 1 of the
    domain's scales) on which dL/dt is at least half its value at ``ce`` and ||s|| > ``eta1``, both certified;
    None if even a point-sized box is not.  ``beta`` None: the fuzzy gain, enclosed through the table from
    ||s||'s enclosure."""
    if not ce.W_hat:
        raise OptionError("counterexample", ce, "needs its W_hat (a counterexample from find_counterexample)")
    f = loop.gain_input_function()
    n, nw = loop.n, loop.nw
    x = ca.SX.sym("x", 2 * n + 1 + nw + n)
    b = ca.SX.sym("beta")
    _, dLdt, sn, wn = f(x, ca.DM(c.W), b)
    F = IntervalFunction(ca.Function("lyapunov_box", [ca.vertcat(x, b)], [ca.vertcat(dLdt, sn, wn)]))
    S = IntervalFunction(ca.Function("s_box", [x], [sn]), centred=False)
    dom = c.domain_spec()
    x0 = np.concatenate([[ce.t], ce.e, ce.de, ce.W_hat, ce.tau_d])
    scale = np.concatenate(
        [
            [dom.t_max],
            np.full(n, dom.e_max),
            np.full(n, dom.de_max),
            np.full(nw, max(c.Wm, 1e-9)),
            np.full(n, amplitude),
        ]
    )
    top = np.concatenate(
        [[dom.t_max], np.full(n, dom.e_max), np.full(n, dom.de_max), np.full(nw, np.inf), np.full(n, amplitude)]
    )

    def certify(rho: float) -> CounterBox | None:
        lo = np.maximum(x0 - rho * scale, np.concatenate([[0.0], -top[1:]]))
        hi = np.minimum(x0 + rho * scale, top)
        (s_enc,) = S.natural([(lo, hi)])[0:1]
        s_lo, s_hi = bounds(s_enc[0])
        if beta is None:
            K1 = float(loop.controller.gains.K1)
            gain = _table_range(loop, K1 * s_lo, K1 * s_hi)
        else:
            gain = interval(beta, beta)
        g_lo, g_hi = bounds(gain)
        e = F.enclose([(np.concatenate([lo, [g_lo]]), np.concatenate([hi, [g_hi]]))])
        d = (float(e.lower[0][0]), float(e.upper[0][0]))
        s = (max(float(e.lower[0][1]), s_lo), min(float(e.upper[0][1]), s_hi))
        if not (d[0] >= 0.5 * ce.dLdt and d[0] > 0 and s[0] > eta1):
            return None
        w = (max(float(e.lower[0][2]), 0.0), float(e.upper[0][2]))  # a norm: the centred form's dip below 0 cut
        return CounterBox(lo.tolist(), hi.tolist(), d, s, w, (g_lo, g_hi), rho, eta1, operations_used([F, S]))

    best = certify(0.0)
    if best is None:
        return None
    a, z = -9.0, 0.0  # log10 of the size: certified at 10^a (or 0), not at 10^z
    got = certify(10.0**a)
    if got is None:
        return best
    best = got
    full = certify(1.0)
    if full is not None:
        return full
    for _ in range(steps):
        m = 0.5 * (a + z)
        got = certify(10.0**m)
        if got is None:
            z = m
        else:
            a, best = m, got
    return best


@dataclass(frozen=True)
class CertifiedUUB:
    """The certified constants and bounds of the UUB argument (module docstring).

    Attributes:
        eps_m: sup ||psi - W^T h|| over the domain [N m], [found, certified].
        skew: sup ||N + N^T||_F along the domain [kg m^2/s].
        b_d: the disturbance bound [N m].
        beta_floor: certified lower bound of the fuzzy gain [N m].
        beta_condition: certified eps_m + b_d [N m]: a constant gain at least this meets the proof's condition.
        lambda_eff: K - n_S / 4, certified from below [N m s/rad].
        eta1_proof: certified eta1' for a constant beta >= ``beta_condition`` (the paper's eta1 up to n_S).
        eta1_fuzzy: certified eta1' for the fuzzy gain.
        eta2_proof, eta2_fuzzy: certified eta2' (for s != 0) for each gain.
        eta1_found: the same corrected bound with the found eps_m (what the searches use).
        box: a certified box of counterexamples above the paper's eta1 with the fuzzy gain, or None.
        wall_time_s: [s] (the chain and the box; the slices' own times are in ``eps_m``).
    """

    eps_m: BoundResult
    skew: BoundResult
    b_d: float
    beta_floor: float
    beta_condition: float
    lambda_eff: float
    eta1_proof: float
    eta1_fuzzy: float
    eta2_proof: float
    eta2_fuzzy: float
    eta1_found: float
    box: CounterBox | None
    wall_time_s: float
    paving: list[tuple[float, float, float]] = field(default_factory=list, repr=False, compare=False)

    @property
    def certified(self) -> bool:
        """The chain closed: every certified constant finite and K - n_S / 4 > 0."""
        return all(
            math.isfinite(v) for v in (self.eps_m.bound, self.skew.bound, self.eta1_fuzzy, self.eta1_proof)
        ) and (self.lambda_eff > 0)

    def to_dict(self) -> dict[str, Any]:
        """The certificate as results.json writes it."""
        return {
            "eps_m": self.eps_m.to_dict(),
            "skew": self.skew.to_dict(),
            "b_d": self.b_d,
            "beta_floor": self.beta_floor,
            "beta_condition": self.beta_condition,
            "lambda_eff": self.lambda_eff,
            "eta1_proof": self.eta1_proof,
            "eta1_fuzzy": self.eta1_fuzzy,
            "eta2_proof": self.eta2_proof,
            "eta2_fuzzy": self.eta2_fuzzy,
            "eta1_found": self.eta1_found,
            "certified": self.certified,
            "box": None if self.box is None else self.box.to_dict(),
            "paving": [list(p) for p in self.paving],
            "wall_time_s": self.wall_time_s,
        }


def _up(a: arb) -> float:
    return bounds(a)[1]


def _thresholds(
    loop: ClosedLoop, c: UUBConstants, eps: float, n_s: float, beta_min: float
) -> tuple[float, float, float]:
    """(K - n_S / 4 from below, eta1' and eta2' from above) for a gain of at least ``beta_min`` (on arb balls)."""
    g = loop.controller.gains
    k, K, Wm = arb(float(g.k)), arb(float(g.K)), arb(float(c.Wm))
    lam = K - arb(float(n_s)) / 4
    slack = arb(float(eps)) + arb(float(c.b_d)) - arb(float(beta_min))
    lo_s, hi_s = bounds(slack)
    slack = arb(0) if hi_s <= 0 else interval(max(lo_s, 0.0), hi_s)
    eta1 = (k * Wm * Wm / 4 + slack) / lam
    eta2 = Wm / 2 + (Wm * Wm / 4 + slack / k).sqrt()
    return bounds(lam)[0], _up(eta1), _up(eta2)


def certify_uub(
    loop: ClosedLoop,
    constants: UUBConstants | None = None,
    *,
    eps: BoundResult | list[BoundResult] | None = None,
    counterexample: Counterexample | None = None,
    max_boxes: int = EPS_BOXES,
    progress: bool = False,
) -> CertifiedUUB:
    """The certificate of the module docstring.

    Args:
        loop: the closed loop.
        constants: its constants (default the loop's, :func:`uub_constants`).
        eps: eps_m's bracket (or the brackets of slices that cover t, as the report's jobs compute them); None
            computes it here with ``max_boxes``.
        counterexample: a searched counterexample above the paper's eta1 with the fuzzy gain, to grow a
            certified box around (None: no box); the box keeps |tau_d,i| <= b_d / sqrt(n), the constants'
            disturbance bound per joint.
        max_boxes: eps_m's box budget when ``eps`` is None.
    """
    t0 = time.perf_counter()
    cl = loop
    c = constants or uub_constants(cl)
    if eps is None:
        eps = certify_eps(cl, c, max_boxes=max_boxes, progress=progress)
    eps_r = combine(eps) if isinstance(eps, list) else eps
    skew = skew_bound(cl, c)
    floor = fuzzy_floor(cl)
    beta_condition = _up(arb(float(eps_r.bound)) + arb(float(c.b_d)))
    lam, eta1_p, eta2_p = _thresholds(cl, c, eps_r.bound, skew.bound, beta_condition)
    _, eta1_f, eta2_f = _thresholds(cl, c, eps_r.bound, skew.bound, floor)
    box = None
    if counterexample is not None:
        amplitude = c.b_d / math.sqrt(cl.n)
        box = counterexample_box(cl, c, counterexample, eta1=c.eta1, amplitude=amplitude)
    paving = sorted((float(a[0]), float(b[0]), float(v)) for a, b, v in eps_r.leaves)
    return CertifiedUUB(
        eps_r, skew, c.b_d, floor, beta_condition, lam, eta1_p, eta1_f, eta2_p, eta2_f,
        corrected_eta1(c, c.beta_range[0]), box, time.perf_counter() - t0, _merge(paving),
    )  # fmt: skip


def _merge(paving: list[tuple[float, float, float]], bins: int = 400) -> list[tuple[float, float, float]]:
    """The paving's largest bound per t bin (the figure's staircase), at most ``bins`` steps."""
    if not paving:
        return []
    t0, t1 = min(p[0] for p in paving), max(p[1] for p in paving)
    edges = np.linspace(t0, t1, bins + 1)
    top = np.full(bins, -np.inf)
    for a, b, v in paving:
        i0 = int(np.clip(np.searchsorted(edges, a, side="right") - 1, 0, bins - 1))
        i1 = int(np.clip(np.searchsorted(edges, b, side="left") - 1, 0, bins - 1))
        top[i0 : i1 + 1] = np.maximum(top[i0 : i1 + 1], v)
    return [(float(edges[i]), float(edges[i + 1]), float(top[i])) for i in range(bins) if np.isfinite(top[i])]
