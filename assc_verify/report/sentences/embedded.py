"""The evidence sentences of the embedded claims (:mod:`assc_verify.claims.embedded`)."""

from __future__ import annotations

from assc_verify.claims.embedded import EmbeddedEvidence
from assc_verify.claims.rules import ClaimRules


def _us(x: float) -> str:
    return f"{x * 1e6:.3g} us"


def budget(ev: EmbeddedEvidence, rules: ClaimRules) -> str:
    targets = ev.targets
    if len(targets) < 2:
        note = next((v["target_note"] for v in ev.checks.values() if v.get("target_note")), "not run")
        return f"The target check did not run ({note})."
    period = ev.period
    worst = max(t["time_per_step_s"][1] for t in targets.values())
    parts = []
    for k, t in targets.items():
        lo, hi = t["time_per_step_s"]
        parts.append(
            f"{k.split('_')[0].upper()}: {t['instructions_per_step']:.0f} instructions per step "
            f"({t['div_sqrt_per_step']:.0f} vdiv/vsqrt, {t['libm_instructions_per_step']:.0f} in libm), "
            f"{_us(lo)} to {_us(hi)}, {t['code_bytes']} bytes of code, {t['stack_bytes']} bytes of stack, "
            f"outputs equal to the host's: {'yes' if t['matches_host'] else 'NO'}"
        )
    return (
        f"The generated single-precision C of one control step, cross-compiled for the Cortex-M4F and run "
        f"under QEMU ({next(iter(targets.values()))['machine']}), at 168 MHz and 1 to 2 cycles per "
        f"instruction: " + "; ".join(parts) + f". The slower law takes at most {worst / period:.2%} of "
        f"the {period:g} s period and fits a period down to {_us(worst)} "
        f"({1 / worst / 1e3:.3g} kHz): also the {ev.stable_period_motors * 1e3:.3g} ms that the "
        f"motor-driven loop needs for stability ({worst / ev.stable_period_motors:.1%} of it) and the "
        f"{ev.stable_period_ideal * 1e3:.3g} ms of the rigid-body loop."
    )


def single_precision(ev: EmbeddedEvidence, rules: ClaimRules) -> str:
    lp = ev.loop
    s, d = lp["numbers"]["assc_single"], lp["numbers"]["assc_double"]
    host = ev.checks["assc_single"]["host_rel_error"]
    same = bool(lp["same_verdicts"])
    return (
        "The generated C in single precision against the library's double-precision law along the emulated "
        f"experiment: largest relative difference tau {host['tau']:.1e}, W {host['W_next']:.1e}, "
        f"v {host['v']:.1e}; duty at most {host['duty']:.2g} (one PWM level). In the loop, ASSC's max "
        f"error after convergence is ({', '.join(f'{x:.3g}' for x in s['max_after'])}) rad in single "
        f"against ({', '.join(f'{x:.3g}' for x in d['max_after'])}) rad in double (the limit cycle is "
        "chaotic, so the trajectories part); the experiment's verdicts (error bounds, ASSC better than ASC) "
        f"{'are the same' if same else 'CHANGE'}: {lp['verdicts']['single']}."
    )


SENTENCES = {"emb.stm32_budget": budget, "emb.single_precision": single_precision}
