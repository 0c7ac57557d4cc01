"""The evidence sentences of the stability claims (:mod:`assc_verify.claims.stability`); each ends by saying
whether its numbers are searched or certified (with the certificate's method, gap and boxes)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from assc_verify.claims.core import SEARCHED, yes_no
from assc_verify.claims.rules import ClaimRules
from assc_verify.claims.stability import EQUATIONS
from assc_verify.report.common import bound_text, how_certified


def _searched(text: str) -> str:
    return f"{text} {SEARCHED}"


def _eps_text(cert: Any) -> str:
    e = cert.eps_m
    return f"eps_m certified in [{e.found:.5g}, {bound_text(e.bound, 5, up=True)}] N m ({how_certified(e)})"


def _certified(text: str, what: str) -> str:
    return f"{text} Certified: {what}."


def _equation(key: str) -> Callable[[Any, ClaimRules], str]:
    def sentence(ev: Any, rules: ClaimRules) -> str:
        c = ev.equations[key].to_dict()
        if c["max_diff_printed"] is None:
            diff = ""
        elif key == "15":
            diff = f" (fraction of states above the bound with the proof's beta: {c['max_diff_printed']:.2g})"
        else:
            diff = f" (largest difference as printed {c['max_diff_printed']:.2e})"
        return _searched(
            f"At 2000 random states of the domain with the exact closed loop{diff}: {c['note']}. "
            f"Correct form: {c['correct_form']} (holds: {yes_no(c['corrected_holds'])}, "
            f"difference {c['max_diff_corrected']:.1e})."
        )

    return sentence


def beta(ev: Any, rules: ClaimRules) -> str:
    d = ev.to_dict()
    br = d["beta_range"]
    text = (
        f"The proof needs beta >= eps_m + b_d = {d['eps_m']:.3g} + {d['b_d']:.3g} = {d['beta_proof']:.3g} N m "
        f"(eps_m by search over the domain, b_d = 0.5 sqrt({(d.get('robot') or {}).get('joints', 3)}) for the "
        "uniform disturbance); the fuzzy system "
        f"of Sec. 2.3 delivers beta in [{br[0]:.3g}, {br[1]:.3g}] N m."
    )
    cert = ev.certified
    if cert is None:
        return _searched(text)
    return _certified(
        text,
        f"{_eps_text(cert)}, so a constant beta >= {bound_text(cert.beta_condition, 5, up=True)} N m meets the "
        "condition; the fuzzy system's largest beta is below even the found eps_m + b_d, so the refutation does "
        "not rest on the search",
    )


def uub_proof(ev: Any, rules: ClaimRules) -> str:
    d = ev.to_dict()
    pc = d["counterexamples"]["paper"]
    cert = ev.certified
    if cert is None:
        return _searched(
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
        )
    if pc is None:
        lead = f"No counterexample in {d['examples']} targeted examples."
    else:
        lead = (
            f"With the proof's beta, the search's state has s = {pc['s_norm']:.3g}, ||W~||_F = {pc['Wt_norm']:.3g} "
            f"> eta2 = {d['eta2']:.3g} and dL/dt = {pc['dLdt']:.3g}: the weight term vanishes with s, so the 'or' "
            "of (16)-(17) fails there."
        )
        if pc["Wt_norm"] > cert.eta2_proof:
            lead += " By the certificate dL/dt < 0 at every s != 0 with that ||W~||_F, so it fails on s = 0 alone."
    return _certified(
        lead,
        f"for any constant beta >= {bound_text(cert.beta_condition, 5, up=True)} N m, dL/dt < 0 wherever "
        f"||s|| > {bound_text(cert.eta1_proof, 5, up=True)} (the paper's eta1 = {d['eta1']:.5g}, up to the "
        f"skew-symmetry slack) and wherever s != 0 and ||W~||_F > {bound_text(cert.eta2_proof, 5, up=True)}; "
        f"{_eps_text(cert)}",
    )


def uub_fuzzy(ev: Any, rules: ClaimRules) -> str:
    d = ev.to_dict()
    fs = d["counterexamples"]["fuzzy_s_branch"]
    text = _searched(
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
    )
    return text if ev.certified is None else _certified(text[: -len(SEARCHED) - 1], _box_text(ev.certified))


def _box_text(cert: Any) -> str:
    b = cert.box
    if b is None:
        return "no box of states around the search's counterexample could be certified"
    return (
        f"on a box of states around the search's counterexample ({b.radius:.2g} of the domain's scales on every "
        f"side) ||s|| >= {bound_text(b.s_norm[0], 4, up=False)} > eta1 and dL/dt >= "
        f"{bound_text(b.dLdt[0], 3, up=False)} > 0: a region of counterexamples to the paper's eta1, not a point"
    )


def uub_certified(ev: Any, rules: ClaimRules) -> str:
    cert = ev.certified
    k = cert.skew
    return (
        f"By the inequality chain of the proof with certified constants: dL/dt < 0 wherever ||s|| > "
        f"{bound_text(cert.eta1_fuzzy, 5, up=True)} for the fuzzy gain (beta >= "
        f"{bound_text(cert.beta_floor, 4, up=False)} N m, the table's smallest knot), and wherever s != 0 and "
        f"||W~||_F > {bound_text(cert.eta2_fuzzy, 4, up=True)}; the searched corrected bound is "
        f"{cert.eta1_found:.4g}. Constants: {_eps_text(cert)}; ||dM/dt - 2C + (dM/dt - 2C)^T||_F <= "
        f"{bound_text(k.bound, 3, up=True)} kg m^2/s ({k.boxes} boxes); b_d = {cert.b_d:.4g} N m. The chain, not "
        "a branch and bound on dL/dt, because the state has 31 dimensions; the certificate assumes the domain, "
        "eq. (18), ||tau_d|| <= b_d and the fitted W, and covers the fuzzy gain's table, not the exact centroid. "
        f"Certified: every constant above; and {_box_text(cert)}."
    )


def sampled(ev: Any, rules: ClaimRules) -> str:
    s = ev.to_dict()["sampled"]
    return _searched(
        "With the paper's gains, as a zero-order-hold control period: largest stable period "
        + "; ".join(
            f"{k.upper()} {v['simulation'] * 1e3:.3g} ms by simulation, {v['linearised'] * 1e3:.3g} ms by "
            f"the linearised sampled loop (spectral radius {v['spectral_radius_at_paper_period']:.3g} at "
            "0.01 s)"
            for k, v in s.items()
        )
        + ". "
        + _where_bisected(s)
        + "The library's simulations read 0.01 s as the logging interval of continuous-time control."
    )


def _where_bisected(s: dict[str, Any]) -> str:
    """Which engine the sampled-data bisections ran on (``search`` of each limit; none before it was stored)."""
    where = {k: v.get("search") for k, v in s.items()}
    confirmed = [k.upper() for k, w in where.items() if w == "compiled"]
    if not confirmed:
        return "The bisections ran on the reference engine. " if all(w == "reference" for w in where.values()) else ""
    ends = (
        "each limit and the next period (unstable)"
        if all(math.isfinite(s[k.lower()]["simulation_unstable_at"]) for k in confirmed)
        else "each limit"
    )
    return (
        f"The bisection{'s' if len(confirmed) > 1 else ''} of {' and '.join(confirmed)} ran on the compiled "
        f"engine; {ends} were run again on the reference engine, which gave the same verdicts. "
    )


MARGIN_UNITS = {"stab.uub_practice": " (log of the allowed to the measured growth)"}
"""What the margin of a claim is measured in, where the sentence gives it with its interval over the seeds."""


def uub_practice(ev: Any, rules: ClaimRules) -> str:
    h = ev.horizon
    m = h.per_seed().mean(axis=0)
    ci = h.drift_interval
    drift = f"{h.drift_mean:.3g}" + (
        "" if ci is None else f" (95 % interval over the seeds [{ci[0]:.3g}, {ci[1]:.3g}])"
    )
    return _searched(
        f"ASSC over {h.duration:g} s, mean over {len(h.seeds)} disturbance seeds: largest ||W_hat||_F "
        f"{m[0]:.3g} over {h.start:g}-{h.start + h.window:g} s and {m[1]:.3g} over the last {h.window:g} s; "
        f"largest ||psi - psi_hat|| {m[2]:.3g} and {m[3]:.3g} N m; drift of ||W_hat||_F {drift} per 100 s (rule: "
        f"the late values at most {rules.horizon_growth:g} times the early ones)."
    )


SENTENCES = {
    **{f"stab.eq{k}": _equation(k) for k in EQUATIONS},
    "stab.beta": beta,
    "stab.uub_proof": uub_proof,
    "stab.uub_fuzzy": uub_fuzzy,
    "stab.sampled": sampled,
    "stab.uub_practice": uub_practice,
    "stab.uub_certified": uub_certified,
}
