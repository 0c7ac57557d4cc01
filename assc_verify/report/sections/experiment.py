"""The experiment section: Sec. 3.2 on the emulated rig, its stability and what it would take."""

from __future__ import annotations

from typing import Any

import numpy as np

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    markdown_table,
)
from assc_verify.report.sentences import render


def experiment_section(ctx: ReportContext, study: Any) -> Section:
    """Sec. 3.2 emulated: the motors, bridge, encoder and 0.01 s digital loop; Figs. 14-16; what it would take
    (``study``: :func:`assc_verify.claims.experiment.measure` with its extras)."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    from assc_verify.claims import experiment

    ev, runs, ex = study.evidence, study.runs, study.extras
    robot = ctx.robot
    other = getattr(opts, "robot", None) is not None
    bounds = ev.bounds if len(ev.bounds) == robot.n else None  # the paper's bounds are its three joints'
    progress("  drawing Figs. 14-16 and the stability map")

    tc = ev.convergence_time
    on = f" on {robot.name}" if other else ""
    figs = {
        "fig14": figures.experiment_errors(
            runs["assc"], out / "exp_fig14_assc_errors.png", f"Fig. 14 emulated: ASSC{on}", bounds
        ).name,
        "fig15": figures.experiment_errors(
            runs["asc"], out / "exp_fig15_asc_errors.png", f"Fig. 15 emulated: ASC{on}"
        ).name,
        "fig16": figures.workspace_tracking(
            ex["tool_paths"],
            runs["assc"].run.t,
            tc,
            out / "exp_fig16_workspace.png",
        ).name,
        "duty": figures.experiment_duty(
            {"ASSC": runs["assc"], "ASC": runs["asc"]}, out / "exp_duty.png", (tc + 10.0, tc + 11.0)
        ).name,
        "warm": figures.experiment_warm_start(
            {"warm start (simulation's weights)": runs["assc"], "zero weights": runs["assc_zero"]},
            out / "exp_warm_start.png",
        ).name,
        "map": figures.experiment_map(ex, ev.period, out / "exp_stability_map.png").name,
    }
    claims = render(experiment.PART, ev, None, figs)

    def errs(x: list[float] | None) -> str:
        return "n/a" if x is None else ", ".join(f"{v:.2g}" for v in x)

    effect_rows = [
        [
            {"none": "(all on)", "motor": "the whole actuator (ideal torque source)"}.get(r["effect"], r["effect"]),
            f"{r['radius']:.3g}",
            "diverges" if r["diverged"] else errs(r["max_error_after_convergence"]),
            ", ".join(f"{v:.0%}" for v in r["saturated_fraction"]),
        ]
        for r in ex["effects"]
    ]
    m = ex["map"]
    j = int(np.argmin(np.abs(m.periods - ev.period)))
    cells = zip(m.gains, m.meets_bounds[:, j], m.radius[:, j], strict=True)
    ok_K = [float(k) for k, good, rad in cells if good and rad < 1]
    ok_text = ", ".join(f"{k:g}" for k in ok_K) or "none of the grid"
    stable_K = ", ".join(f"{float(k):g}" for k, rad in zip(m.gains, m.radius[:, j], strict=True) if rad < 1)
    vs_K = ", ".join(f"{'>= ' if tk >= 0.05 else ''}{tk * 1e3:.3g} ms at K = {k:g}" for k, tk in ex["period_vs_K"])
    vs_J = ", ".join(f"{tj * 1e3:.3g} ms at {j:g} kg m^2" for j, tj in ex["period_vs_Jm"])
    grid_text = ", ".join(f"{k:g}" for k in m.gains)
    att = ex["period_attribution"]
    total = att.full - att.none
    names = {"back_emf": "back-EMF", "rotor_inertia": "rotor inertia", "inductance": "armature inductance"}
    attribution_rows = [
        [
            names.get(e, e.replace("_", " ")),
            f"{att.alone[e] * 1e3:+.3f}",
            f"{att.removed[e] * 1e3:+.3f}",
            f"{att.shapley[e] * 1e3:+.3f} [{att.shapley_interval[e][0] * 1e3:+.3f}, "
            f"{att.shapley_interval[e][1] * 1e3:+.3f}]",
            f"{att.shapley[e] / total:+.0%}",
        ]
        for e in att.shapley
    ]
    hw = runs["assc"].hardware
    summary = runs["assc"].summary()
    md = f"""
The experiment is emulated: each joint's DC motor (armature R = {hw.resistance:g} ohm, L = {hw.inductance * 1e3:g} mH,
k_t = k_e = {hw.torque_constant:g}, rotor {hw.rotor_inertia:g} kg m^2) turns the URDF joint through a
{hw.gear_ratio:g}:1 gearbox (efficiency {hw.gear_efficiency:g}); an L298 H-bridge on {hw.supply_voltage:g} V
(drop {hw.bridge_drop:g} V) applies a {hw.pwm_bits:g}-bit PWM duty; an encoder of {hw.encoder_counts:g} counts per
motor turn gives {ev.resolution:.2g} rad per count at the joint. The controller samples every {ev.period:g} s,
differentiates the counts for the velocity, runs the same law as the simulations, advances the weights by one Euler
step and maps torque to voltage by inverting the motor model. {
        _plant_sentence(robot, other)
    } Every motor number is assumed (no datasheet of the Scorbot's motor
was found) and has a range in the assumed values; the weights start from the end of the paper's simulation
(seed {opts.seed}){" on " + robot.name if other else ""}.

Actuator scale: the rotor reflected through the gear adds {ev.reflected_inertia:.3g} kg m^2 to each joint
({_inertia_scale(robot, other)}), back-EMF damping {ev.back_emf_damping:.3g} N m s/rad,
stall torque {ev.stall_torque:.3g} N m.

ASSC, emulated at the paper's period: max error after {tc:g} s {errs(summary["max_error_after_convergence"])} rad
(paper: {", ".join(f"{b:g}" for b in ev.bounds)}{"" if bounds is not None else ", for its three joints"}), duty
clipped at {", ".join(f"{v:.0%}" for v in summary["saturated_fraction"])} of the instants. One
{runs["assc"].run.t[-1]:.3g} s emulation takes {runs["assc"].wall_time_s:.2f} s.

![Fig. 14]({figs["fig14"]})

![Fig. 15]({figs["fig15"]})

![Fig. 16]({figs["fig16"]})

![duty]({figs["duty"]})

![warm start]({figs["warm"]})

**Each actuator effect switched off in turn** (at {ev.period:g} s; radius: of the linearised period, stable below 1;
errors after {tc:g} s per joint [rad]; clipped: share of the instants whose duty was clipped):

{markdown_table(["switched off", "radius", "max error after convergence", "clipped"], effect_rows)}

**Where the longer stable period comes from** (the linearised loop's largest stable period with the effects it
keeps switched on in every combination, 16 bisections to {att.rtol:.1%}; from {att.none * 1e3:.3f} ms with none,
{att.ideal * 1e3:.3f} ms with an ideal torque source, to {att.full * 1e3:.3f} ms with all: a change of
{total * 1e3:+.3f} ms; each effect switched on alone from none, switched off alone from all, and its Shapley share,
its change averaged over the orders of switching the effects on, with the bounds the bisections' brackets give;
the shares add up to the change) [ms]:

{markdown_table(["effect", "on alone", "off alone", "Shapley share", "of the change"], attribution_rows)}

**What it would take.** The largest stable period with the paper's K = 25 is {ev.largest_stable_period * 1e3:.3g} ms
with the motors ({ev.largest_stable_period_ideal * 1e3:.3g} ms with an ideal torque source). Against K it is
{vs_K}; against the rotor inertia (K = 25)
{vs_J}.
{
        f"At {ev.period:g} s the loop is stable and within the paper's bounds for K in {{{ok_text}}} N m s/rad"
        if bounds is not None
        else f"At {ev.period:g} s the linearised loop is stable for K in {{{stable_K or 'none of the grid'}}} N m s/rad"
    }
(grid {grid_text}).

![map]({figs["map"]})
"""
    results = {
        "evidence": ev.to_dict(),
        "runs": {k: v.summary() for k, v in runs.items()},
        "effects": ex["effects"],
        "period_attribution": att.to_dict(),
        "period_vs_K": ex["period_vs_K"],
        "period_vs_Jm": ex["period_vs_Jm"],
        "map": m.to_dict(),
    }
    return Section(
        key="experiment",
        title=f"Experiment (Sec. 3.2), emulated{on}: motors, H-bridge, encoders, 0.01 s digital loop",
        claims=claims,
        markdown=md.strip() + "\n",
        results=results,
        figures=list(figs.values()),
    )


def _plant_sentence(robot: Any, other: bool) -> str:
    if not other:
        return "The rigid-body plant is eq. (18), the model the cross-check validated; the motors add to it."
    return (
        f"The rig is the paper's (one such motor on each of {robot.name}'s {robot.n} joints); the rigid-body plant is "
        f"{robot.name}'s own dynamics model ({robot.dynamics.name}), the model the cross-check validated; the "
        "motors add to it."
    )


def _inertia_scale(robot: Any, other: bool) -> str:
    if not other:
        return "the paper's largest link inertia is 0.011 kg m^2"
    w = np.linalg.eigvalsh(robot.rigid_body.mass_matrix(robot.home))
    return f"{robot.name}'s M at its home pose has eigenvalues from {w[0]:.3g} to {w[-1]:.3g} kg m^2"
