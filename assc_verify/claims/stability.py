"""The stability claims of Sec. 2.4: the displayed steps of the proof, the beta condition, the UUB claim for the
proof's and for the fuzzy beta, the sampled-data limit, and the weights' boundedness over a long run.

The evidence is :class:`assc_verify.stability.StabilityResult` (the UUB constants over the operating domain,
the hypothesis searches of dL/dt along the exact closed loop, the equation checks, the sampled-data limits):
:func:`evidence` computes it at the assumed values.  Each claim is declared below with its rule.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from assc_verify.claims.assumptions import Inputs
from assc_verify.claims.core import (
    CONFIRMED,
    NOT_CHECKABLE,
    REFUTED,
    ClaimSpec,
    Judgement,
    Part,
    seed_interval,
    significant,
)
from assc_verify.claims.rules import ClaimRules
from assc_verify.spread import seed_means

DOMAIN = ("domain.e_max", "domain.de_max")
"""The operating domain over which the ideal weights, eps_m and the searches are taken."""

EQUATIONS = {
    "4": "M ds/dt = ... = -C s - tau + psi + tau_d",
    "10": "M ds/dt = (-K + C) s + W~^T phi + (eps + tau_d - beta sgn(s))",
    "14": "dL/dt = -s^T K s + k ||s|| tr(W~^T (W_M - W~_M)) + (eps + tau_d - beta sgn(s))",
    "15": "dL/dt <= -lambda_min(K) ||s||^2 + k ||s|| ||W~||_F (W_m - ||W~||_F)",
}
"""The displayed steps of the derivation that are checked, with their quotes."""


def evidence(
    inputs: Inputs | None = None,
    robot: Any = None,
    *,
    seed: int = 0,
    examples: int = 40,
    sampled: bool = False,
    limits: dict[str, Any] | None = None,
    horizon: Any = None,
    certify: bool = False,
    certified_eps: list[Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> Any:
    """The stability analysis at these assumed values (:func:`assc_verify.stability.analyse`).

    Args:
        inputs: the assumed values (the operating domain).
        robot: the robot the claims are asked of (its own closed loop: n-joint ASSC with the paper's gains on its
            dynamics model, along its own task); None: the paper's robot at its printed table (these claims do not
            read model.*).
        seed, examples: the searches' seed and examples per search.
        sampled: also find the largest stable sampling period (compiled-engine bisections confirmed on the
            reference engine), or take ``limits`` (controller -> :class:`~assc_verify.stability.sampled.
            SampledLimit`) computed elsewhere.
        horizon: the weights over a long horizon (:func:`assc_verify.stability.long_horizon`), which
            ``stab.uub_practice`` reads; None leaves that claim unjudged.
        certify, certified_eps: certify the constants and the corrected bound, which ``stab.uub_certified``
            reads (:mod:`assc_verify.stability.certified`; ``certified_eps``: eps_m's brackets over slices of t
            computed elsewhere); without either that claim is not judged.
        progress: called with one line per step.
    """
    from assc_verify.stability import analyse

    inputs = inputs or Inputs()
    return analyse(
        robot=Inputs().robot() if robot is None else robot,
        examples=examples,
        seed=seed,
        sampled=sampled,
        progress=progress,
        limits=limits,
        domain=inputs.domain(),
        horizon=horizon,
        certify=certify,
        certified_eps=certified_eps,
    )


def shortest_horizon() -> float:
    """The shortest long horizon ``stab.uub_practice`` can be judged on: the early window's start and two windows
    [s] (:mod:`assc_verify.stability.horizon`)."""
    from assc_verify.stability.horizon import START, WINDOW

    return START + 2 * WINDOW


def _equation(key: str) -> Callable[[Any, ClaimRules], Judgement]:
    def judge(ev: Any, rules: ClaimRules) -> Judgement:
        return Judgement(CONFIRMED if ev.equations[key].holds_as_printed else REFUTED)

    judge.__doc__ = f"Eq. ({key}) holds as printed at random states of the domain with the exact closed loop."
    return judge


def _beta(ev: Any, rules: ClaimRules) -> Judgement:
    """The fuzzy system's largest beta reaches eps_m + b_d."""
    c = ev.constants
    return Judgement(CONFIRMED if c.beta_range[1] >= c.beta_proof else REFUTED)


def _uub_proof(ev: Any, rules: ClaimRules) -> Judgement:
    """No state with ||s|| > eta1 or ||W~||_F > eta2 where dL/dt >= 0, with the proof's beta."""
    return Judgement(CONFIRMED if ev.paper_claim_holds else REFUTED)


def _uub_fuzzy(ev: Any, rules: ClaimRules) -> Judgement:
    """The same with the fuzzy beta the paper runs."""
    return Judgement(CONFIRMED if ev.fuzzy_beta_claim_holds else REFUTED)


def _sampled(ev: Any, rules: ClaimRules) -> Judgement | None:
    """Stable at the paper's 0.01 s as a zero-order-hold control period (by simulation, the worse law); not
    judged when the sampled-data limit was not computed."""
    if ev.sampled is None:
        return None
    worst = max(v.simulation for v in ev.sampled.values())
    return Judgement(CONFIRMED if worst >= 0.01 else REFUTED)


def _uub_practice(ev: Any, rules: ClaimRules) -> Judgement | None:
    """Over a long run the weights' and the approximation error's largest values in the last window stay within
    ``horizon_growth`` times those in the early window, on the seeds' means (margin: the smaller log of the
    allowed to the measured ratio); not checkable where its interval over the seeds contains zero; not judged
    without the long runs."""
    import numpy as np

    h = ev.horizon
    if h is None:
        return None
    rows = h.per_seed()
    if not np.all(np.isfinite(rows)):
        return Judgement(REFUTED)
    g = rules.horizon_growth

    def margins_of(idx: Any) -> Any:
        m = seed_means(rows, idx)
        return np.minimum(np.log(g * m[..., 0] / m[..., 1]), np.log(g * m[..., 2] / m[..., 3]))

    margin = float(margins_of(np.arange(len(rows))))
    verdict = CONFIRMED if margin >= 0 else REFUTED
    return significant(verdict, margin, seed_interval(margins_of, len(rows)))


def _uub_certified(ev: Any, rules: ClaimRules) -> Judgement | None:
    """The corrected bound is certified: the inequality chain closes with certified constants (every one finite,
    K - n_S / 4 > 0), and no searched counterexample lies above the certified eta1' (one would contradict the
    certificate); margin: the certified fuzzy-gain eta1' over the largest searched ||s|| of a counterexample
    (log); not checkable if a constant's bound is not finite; not judged without the certification."""
    import math

    cert = ev.certified
    if cert is None:
        return None
    searched = [
        ce.s_norm
        for ce in (ev.counterexample_fuzzy_s_branch, ev.corrected_counterexample, ev.counterexample_fuzzy)
        if ce is not None
    ]
    top = max(searched, default=0.0)
    if top > cert.eta1_fuzzy or (
        ev.corrected_counterexample_proof is not None and ev.corrected_counterexample_proof.s_norm > cert.eta1_proof
    ):
        return Judgement(REFUTED)
    if not cert.certified:
        return Judgement(NOT_CHECKABLE)
    return Judgement(CONFIRMED, math.log(cert.eta1_fuzzy / top) if top > 0 else None)


CLAIMS = (
    *(ClaimSpec(f"stab.eq{k}", quote, f"Sec. 2, eq. ({k})", DOMAIN, _equation(k)) for k, quote in EQUATIONS.items()),
    ClaimSpec("stab.beta", "beta = eps_m + b_d", "Sec. 2.3, eq. (9)", DOMAIN, _beta),
    ClaimSpec(
        "stab.uub_proof",
        "dL/dt < 0 if ||s|| > eta1 (16) or ||W~||_F > eta2 (17) ... UUB",
        "Sec. 2.4, eqs. (16)-(17)",
        DOMAIN,
        _uub_proof,
    ),
    ClaimSpec(
        "stab.uub_fuzzy",
        "the synchronization errors and approximation errors are ultimately uniformly bounded (UUB)",
        "Sec. 2.4, for the controller of Sec. 3.1",
        DOMAIN,
        _uub_fuzzy,
    ),
    ClaimSpec(
        "stab.uub_certified",
        "the synchronization errors and approximation errors are ultimately uniformly bounded (UUB)",
        "Sec. 2.4, with the corrected bound eta1', certified",
        DOMAIN,
        _uub_certified,
        "certified",
        swept=False,
    ),
    ClaimSpec(
        "stab.sampled",
        "sampling time 0.01s ... STM32F407 microcontroller to implement the controllers",
        "Sec. 3.1, 3.2",
        (),
        _sampled,
        swept=False,
    ),
    ClaimSpec(
        "stab.uub_practice",
        "the synchronization tracking and approximation errors of NN are UUB stable",
        "Sec. 4, over a run twenty times the paper's",
        ("rules.horizon_growth",),
        _uub_practice,
        "horizon",
        swept=False,
    ),
)

PART = Part(
    "stab",
    "the Lyapunov proof of Sec. 2.4 along the exact closed loop",
    CLAIMS,
    evidence,
    (("examples", 40),),
    cost="UUB constants and three hypothesis searches, about 6 s",
)
