"""The embedded claims of Sec. 3.2: the law fits the STM32F407, and single precision changes nothing.

Decided from :func:`assc_verify.embedded.check.embedded_evidence`: the instruction count of one
step on the emulated Cortex-M4F and the time range it gives at 168 MHz, and the experiment rerun
with the generated single- and double-precision C in the loop.
"""

from __future__ import annotations

from typing import Any

from assc_verify.study.claims import CONFIRMED, NOT_CHECKABLE, REFUTED, Claim
from assc_verify.study.experiment import bounds_hold, tracks_better

CLAIM_IDS = ("emb.stm32_budget", "emb.single_precision")


def loop_verdicts(loop: dict[str, Any]) -> dict[str, Any]:
    """The experiment's verdicts (error bounds, ASSC better than ASC) with the double- and with the single-
    precision C in the loop, by the experiment claims' own rules, and whether they are the same: ``loop``
    (:func:`assc_verify.embedded.check.single_precision_loop`) with ``verdicts`` and ``same_verdicts``."""
    nums = loop["numbers"]
    verdicts = {}
    for prec in ("double", "single"):
        a, b = nums[f"assc_{prec}"], nums[f"asc_{prec}"]
        verdicts[prec] = {
            "exp.error_bounds": bounds_hold(a["max_after"]),
            "exp.assc_tracks_better": tracks_better(
                {"rms": a["rms"], "max_after": a["max_norm_after"]}, {"rms": b["rms"], "max_after": b["max_norm_after"]}
            ),
        }
    return {**loop, "verdicts": verdicts, "same_verdicts": verdicts["double"] == verdicts["single"]}


def _us(x: float) -> str:
    return f"{x * 1e6:.3g} us"


def embedded_claims(ev: dict[str, Any], figures: dict[str, str] | None = None) -> list[Claim]:
    """The two embedded rows."""
    claims = []
    period = ev["period"]
    targets = {k: v["target"] for k, v in ev["checks"].items() if v.get("target")}
    if len(targets) < 2:
        note = next((v["target_note"] for v in ev["checks"].values() if v.get("target_note")), "not run")
        claims.append(
            Claim(
                id="emb.stm32_budget",
                quote="We use the STM32F407 microcontroller to implement the controllers",
                where="Sec. 3.2",
                verdict=NOT_CHECKABLE,
                evidence=f"The target check did not run ({note}).",
            )
        )
    else:
        worst = max(t["time_per_step_s"][1] for t in targets.values())
        fits = worst <= period
        parts = []
        for k, t in targets.items():
            lo, hi = t["time_per_step_s"]
            parts.append(
                f"{k.split('_')[0].upper()}: {t['instructions_per_step']:.0f} instructions per step "
                f"({t['div_sqrt_per_step']:.0f} vdiv/vsqrt, {t['libm_instructions_per_step']:.0f} in libm), "
                f"{_us(lo)} to {_us(hi)}, {t['code_bytes']} bytes of code, {t['stack_bytes']} bytes of stack, "
                f"outputs equal to the host's: {'yes' if t['matches_host'] else 'NO'}"
            )
        claims.append(
            Claim(
                id="emb.stm32_budget",
                quote="We use the STM32F407 microcontroller to implement the controllers",
                where="Sec. 3.2",
                verdict=CONFIRMED if fits else REFUTED,
                evidence=(
                    f"The generated single-precision C of one control step, cross-compiled for the Cortex-M4F and run "
                    f"under QEMU ({next(iter(targets.values()))['machine']}), at 168 MHz and 1 to 2 cycles per "
                    f"instruction: " + "; ".join(parts) + f". The slower law takes at most {worst / period:.2%} of "
                    f"the {period:g} s period and fits a period down to {_us(worst)} "
                    f"({1 / worst / 1e3:.3g} kHz): also the {ev['stable_period_motors'] * 1e3:.3g} ms that the "
                    f"motor-driven loop needs for stability ({worst / ev['stable_period_motors']:.1%} of it) and the "
                    f"{ev['stable_period_ideal'] * 1e3:.3g} ms of the rigid-body loop."
                ),
                figure=(figures or {}).get("budget"),
                margin=float(period / worst),
            )
        )
    lp = ev["loop"]
    s, d = lp["numbers"]["assc_single"], lp["numbers"]["assc_double"]
    host = ev["checks"]["assc_single"]["host_rel_error"]
    same = bool(lp["same_verdicts"])
    claims.append(
        Claim(
            id="emb.single_precision",
            quote="We use the STM32F407 microcontroller to implement the controllers",
            where="Sec. 3.2 (the STM32F407's FPU is single precision)",
            verdict=CONFIRMED if same else REFUTED,
            evidence=(
                "The generated C in single precision against the library's double-precision law along the emulated "
                f"experiment: largest relative difference tau {host['tau']:.1e}, W {host['W_next']:.1e}, "
                f"v {host['v']:.1e}; duty at most {host['duty']:.2g} (one PWM level). In the loop, ASSC's max "
                f"error after convergence is ({', '.join(f'{x:.3g}' for x in s['max_after'])}) rad in single "
                f"against ({', '.join(f'{x:.3g}' for x in d['max_after'])}) rad in double (the limit cycle is "
                "chaotic, so the trajectories part); the experiment's verdicts (error bounds, ASSC better than ASC) "
                f"{'are the same' if same else 'CHANGE'}: {lp['verdicts']['single']}."
            ),
        )
    )
    return claims
