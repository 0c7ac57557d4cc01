"""The stability claims of Sec. 2.4: their rules (:func:`stability_claims`) and their judge as a function of the
assumed values (:func:`judge_stability`).

Assumptions read: ``domain.e_max`` and ``domain.de_max`` (the operating domain over which the ideal
weights, eps_m and the searches are taken); the closed loop is the paper's printed model.  The
sampled-data claim (``stab.sampled``) depends on no assumed value and is not re-judged here.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from assc_verify.study.assumptions import Inputs
from assc_verify.study.claims import CONFIRMED, REFUTED, SEARCHED, Claim, yes_no

INPUTS = ("domain.e_max", "domain.de_max")
CLAIM_IDS = ("stab.eq4", "stab.eq10", "stab.eq14", "stab.eq15", "stab.beta", "stab.uub_proof", "stab.uub_fuzzy")


def judge_stability(inputs: Inputs | None = None, *, seed: int = 0, examples: int = 40) -> list[Claim]:
    """The stability claims judged at these assumed values (searches of ``examples`` examples each)."""
    from assc_verify.stability import analyse

    inputs = inputs or Inputs()
    res = analyse(examples=examples, seed=seed, sampled=False, domain=inputs.domain())
    return [c for c in stability_claims(res.to_dict()) if c.id in CLAIM_IDS]


def stability_claims(d: dict[str, Any]) -> list[Claim]:
    """The rows of Sec. 2.4 from ``StabilityResult.to_dict()``: searches, derivation checks, sampled-data limit."""
    eq = d["equation_checks"]
    claims = []
    for key, quote in (
        ("4", "M ds/dt = ... = -C s - tau + psi + tau_d"),
        ("10", "M ds/dt = (-K + C) s + W~^T phi + (eps + tau_d - beta sgn(s))"),
        ("14", "dL/dt = -s^T K s + k ||s|| tr(W~^T (W_M - W~_M)) + (eps + tau_d - beta sgn(s))"),
        ("15", "dL/dt <= -lambda_min(K) ||s||^2 + k ||s|| ||W~||_F (W_m - ||W~||_F)"),
    ):
        c = eq[key]
        if c["max_diff_printed"] is None:
            diff = ""
        elif key == "15":
            diff = f" (fraction of states above the bound with the proof's beta: {c['max_diff_printed']:.2g})"
        else:
            diff = f" (largest difference as printed {c['max_diff_printed']:.2e})"
        claims.append(
            Claim(
                id=f"stab.eq{key}",
                quote=quote,
                where=f"Sec. 2, eq. ({key})",
                verdict=CONFIRMED if c["holds_as_printed"] else REFUTED,
                evidence=(
                    f"At 2000 random states of the domain with the exact closed loop{diff}: {c['note']}. "
                    f"Correct form: {c['correct_form']} (holds: {yes_no(c['corrected_holds'])}, "
                    f"difference {c['max_diff_corrected']:.1e})."
                ),
            )
        )
    br = d["beta_range"]
    claims.append(
        Claim(
            id="stab.beta",
            quote="beta = eps_m + b_d",
            where="Sec. 2.3, eq. (9)",
            verdict=CONFIRMED if br[1] >= d["beta_proof"] else REFUTED,
            evidence=(
                f"The proof needs beta >= eps_m + b_d = {d['eps_m']:.3g} + {d['b_d']:.3g} = {d['beta_proof']:.3g} N m "
                "(eps_m by search over the domain, b_d = 0.5 sqrt(3) for the uniform disturbance); the fuzzy system "
                f"of Sec. 2.3 delivers beta in [{br[0]:.3g}, {br[1]:.3g}] N m."
            ),
        )
    )
    ce = d["counterexamples"]
    pc = ce["paper"]
    claims.append(
        Claim(
            id="stab.uub_proof",
            quote="dL/dt < 0 if ||s|| > eta1 (16) or ||W~||_F > eta2 (17) ... UUB",
            where="Sec. 2.4, eqs. (16)-(17)",
            verdict=CONFIRMED if d["paper_claim_holds"] else REFUTED,
            evidence=(
                (
                    f"With the proof's beta = eps_m + b_d, hypothesis ({d['examples']} examples, targeted, shrunk) "
                    f"finds ||s|| = {pc['s_norm']:.3g}, ||W~||_F = {pc['Wt_norm']:.3g} > eta2 = {d['eta2']:.3g} with "
                    f"dL/dt = {pc['dLdt']:.3g}: on s = 0 the weight error does not make L decrease, so the 'or' needs "
                    f"s != 0 and (17) alone gives no UUB of W~. "
                    if pc is not None
                    else f"No counterexample in {d['examples']} targeted examples. "
                )
                + f"The branch ||s|| > eta1 = {d['eta1']:.3g} holds: {yes_no(d['corrected_claim_holds_proof_beta'])} "
                f"(Wm = {d['Wm']:.3g}, eps_m = {d['eps_m']:.3g} N m)."
            ),
        )
    )
    fs = ce["fuzzy_s_branch"]
    claims.append(
        Claim(
            id="stab.uub_fuzzy",
            quote="the synchronization errors and approximation errors are ultimately uniformly bounded (UUB)",
            where="Sec. 2.4, for the controller of Sec. 3.1",
            verdict=CONFIRMED if d["fuzzy_beta_claim_holds"] else REFUTED,
            evidence=(
                (
                    f"With the fuzzy beta the paper runs, hypothesis finds ||s|| = {fs['s_norm']:.3g} > eta1 = "
                    f"{d['eta1']:.3g}, ||W~||_F = {fs['Wt_norm']:.3g}, tau_d = "
                    f"({', '.join(f'{v:.2f}' for v in fs['tau_d'])}) N m, where dL/dt = {fs['dLdt']:.3g} > 0. "
                    if fs is not None
                    else "No counterexample on the ||s|| branch. "
                )
                + f"Corrected bound for this controller: eta1' = eta1 + (eps_m + b_d - beta_min) / lambda_min(K) = "
                f"{d['corrected_eta1']:.3g}; the search finds no counterexample above it: "
                f"{yes_no(d['corrected_claim_holds'])}."
            ),
        )
    )
    if d["sampled"] is not None:
        s = d["sampled"]
        worst = max(v["simulation"] for v in s.values())
        claims.append(
            Claim(
                id="stab.sampled",
                quote="sampling time 0.01s ... STM32F407 microcontroller to implement the controllers",
                where="Sec. 3.1, 3.2",
                verdict=CONFIRMED if worst >= 0.01 else REFUTED,
                evidence=(
                    "With the paper's gains, as a zero-order-hold control period: largest stable period "
                    + "; ".join(
                        f"{k.upper()} {v['simulation'] * 1e3:.3g} ms by simulation, {v['linearised'] * 1e3:.3g} ms by "
                        f"the linearised sampled loop (spectral radius {v['spectral_radius_at_paper_period']:.3g} at "
                        "0.01 s)"
                        for k, v in s.items()
                    )
                    + ". The library's simulations read 0.01 s as the logging interval of continuous-time control."
                ),
            )
        )
    return [dataclasses.replace(c, evidence=f"{c.evidence} {SEARCHED}") for c in claims]
