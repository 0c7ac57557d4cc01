"""The embedded section: the control step as C on the host and on an emulated Cortex-M4F."""

from __future__ import annotations

from typing import Any

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    markdown_table,
)
from assc_verify.report.sentences import render


def embedded_section(ctx: ReportContext, evidence: Any) -> Section:
    """Sec. 3.2's microcontroller: the law as generated C, on the host and on an emulated Cortex-M4F
    (``evidence``: :func:`assc_verify.claims.embedded.evidence`)."""
    out = ctx.out
    from assc_verify.claims import embedded
    from assc_verify.embedded.check import DOUBLE_RTOL, SINGLE_RTOL, TARGET_RTOL

    missing = evidence.missing_tools
    ev = evidence.to_dict()
    figs = {}
    if evidence.targets:
        figs["budget"] = figures.embedded_budget(ev, out / "embedded_budget.png").name
    claims = render(embedded.PART, evidence, None, figs)
    rows = []
    for k, v in ev["checks"].items():
        t = v.get("target") or {}
        rows.append(
            [
                k.replace("_", ", "),
                f"{v['host_max_rel_error']:.1e}",
                f"{v['host_rel_error']['duty']:.2g}",
                f"{t['instructions_per_step']:.0f}" if t else "-",
                f"{t['time_per_step_s'][0] * 1e6:.3g}-{t['time_per_step_s'][1] * 1e6:.3g}" if t else "-",
                f"{t['code_bytes']}" if t else "-",
                f"{t['stack_bytes']}" if t else "-",
                ("yes" if t["matches_host"] else "NO") if t else "-",
            ]
        )
    note = (
        ""
        if not missing
        else f"\nThe target check did not run here ({', '.join(missing)} missing); `scripts/embedded-check --install` "
        "installs the toolchain and QEMU.\n"
    )
    robot = ctx.robot
    other = getattr(ctx.opts, "robot", None) is not None
    whose = (
        f" for {robot.name}'s {robot.n} joints (its model's parameters and its reference's numbers are the C's inputs)"
    )
    md = f"""
`assc-verify codegen{" --robot " + str(ctx.opts.robot) if other else ""}` writes one control step of each adaptive
law as C{whose if other else ""}, by CasADi's code generation of the very
expression the emulation runs (encoder angles in; velocity by differences; the law; one explicit Euler step of
the weights; torque to duty out), with a named-argument wrapper and no heap or global state. In single precision
every literal and maths function is the float one (checked with `-Wdouble-promotion`). The C is built on the host
and replayed along the emulated experiment ({ev["checks"]["assc_single"]["steps_checked"]} steps): double precision
must equal the library to {DOUBLE_RTOL:g} relative, single to {SINGLE_RTOL:g} (duty to one PWM level). On the
target it is cross-compiled for the Cortex-M4F (`-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2`)
and run under QEMU's netduinoplus2 (STM32F405, the F407's core) with semihosting; its outputs must match the
host's single-precision ones to {TARGET_RTOL:g} of each output's scale (libm differs by an ulp or two) and the
duty to one PWM level. Instructions are counted exactly from QEMU's one-instruction-per-block trace; time at 168
MHz takes 1 to 2 cycles per instruction plus 13 for each vdiv/vsqrt.
{note}
{markdown_table(["law, precision", "host rel. error", "duty diff.", "instructions", "time [us]", "code [B]",
                 "stack [B]", "target = host"], rows)}
"""  # fmt: skip
    if "budget" in figs:
        md += f"\n![budget]({figs['budget']})\n"
    return Section(
        key="embedded",
        title="The law on the microcontroller (Sec. 3.2): generated C, host and Cortex-M4F"
        + (f", for {robot.name}" if other else ""),
        claims=claims,
        markdown=md.strip() + "\n",
        results=ev,
        figures=list(figs.values()),
    )
