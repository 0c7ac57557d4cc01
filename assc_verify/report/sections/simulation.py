"""The simulation section: every controller on the paper's scenario, the seeded runs, the engines compared."""

from __future__ import annotations

import dataclasses
from typing import Any

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    fmt_angles,
    markdown_table,
)
from assc_verify.report.sentences import render


def simulation_section(ctx: ReportContext, study: Any) -> Section:
    """Closed-loop runs of every controller on the paper's scenario; Figs. 6-13; engine and step checks; on
    another robot the same, along its task, with the gains scaled to its lightest joint where the paper's are
    past it (``study``: :func:`assc_verify.claims.simulation.measure` with its extras)."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    from assc_verify.claims import simulation
    from assc_verify.claims.assumptions import Inputs
    from assc_verify.control import make_controller

    inputs = Inputs()
    other = getattr(opts, "robot", None) is not None
    on = f" on {ctx.robot.name}" if other else ""
    sc = simulation.shortened(inputs.scenario(seed=opts.seed), opts.duration if other else None)
    runs, ev, err = study.runs, study.evidence, study.approximation
    checks, steps = study.engine_check, study.step_study
    stats = {name: dataclasses.asdict(getattr(ev, name)) for name in ("assc", "asc")}
    better_after = ev.assc_better_after_fraction
    a, b = runs["assc"], runs["asc"]
    assc_gains = make_controller("assc").gains
    t = a.result.t
    progress("  drawing Figs. 6-13")
    paths = study.paths
    figs = {
        "fig6": figures.weights(a, out / "fig06_weights_assc.png", f"Fig. 6: weights of ASSC{on}").name,
        "fig7": figures.approximation(
            a, err, out / "fig07_approximation_error.png", f"Fig. 7: approximation error of ASSC{on}"
        ).name,
        "fig8": figures.tracking_errors(
            a, out / "fig08_tracking_errors_assc.png", f"Fig. 8: tracking errors of ASSC{on}"
        ).name,
        "fig9": figures.tracking_errors(
            b, out / "fig09_tracking_errors_asc.png", f"Fig. 9: tracking errors of ASC{on}"
        ).name,
        "fig10": figures.workspace_tracking(paths, t, 0.0, out / "fig10_workspace_whole_run.png").name,
        "fig11": figures.workspace_tracking(
            paths, t, sc.convergence_time, out / "fig11_workspace_after_convergence.png"
        ).name,
        "fig12": figures.control_torques(
            a, out / "fig12_control_inputs_assc.png", f"Fig. 12: control inputs of ASSC{on}"
        ).name,
        "fig13": figures.control_torques(
            b, out / "fig13_control_inputs_asc.png", f"Fig. 13: control inputs of ASC{on}"
        ).name,
    }
    claims = render(simulation.PART, ev, inputs.rules(), figs)
    comp_rows = []
    for name, r in runs.items():
        m = r.metrics
        comp_rows.append(
            [
                name,
                make_controller(name).description,
                f"{m.rms_error:.4g}",
                f"{m.max_error_after_convergence:.3g}",
                f"{m.max_sync_error_after_convergence:.3g}",
                f"{m.max_cartesian_error_after_convergence * 1e3:.3g}",
                f"{m.chattering_tv:.4g}",
                f"{m.chattering_hf_energy:.3g}",
                f"{m.peak_torque:.4g}",
                f"{m.control_energy:.4g}",
                "yes" if r.result.diverged else "no",
            ]
        )
    check_rows = [
        [
            n,
            f"{c.max_state_difference:.2e}",
            f"{max(c.metric_differences.values()):.2e}",
            f"{c.rtf_fast:.1f}",
            f"{c.rtf_reference:.3f}",
        ]
        for n, c in checks.items()
    ]
    step_rows = [
        [n, f"{s.step:g}", *(f"{s.relative_difference[k]:.2e}" for k in study.headline)] for n, s in steps.items()
    ]
    fast_compile = max(r.result.compile_time_s for r in runs.values())
    batch_where = (
        "in this section's process, the report's other jobs on the other cores"
        if ctx.inner_workers == 1
        else "both cores"
    )
    phi0 = fmt_angles([float(v) for v in a.result.phi[0]])
    where = (
        f" on {ctx.robot.name} ({ctx.robot.n} joints), along its task (the trajectory section) with the library's "
        f"n-joint laws (ASSC's synchronisation error runs around the ring of its {ctx.robot.n} joints, its RBF "
        f"network has 7 x {ctx.robot.n} weights)"
        if other
        else ""
    )
    md = f"""
Every controller runs on the paper's scenario{where} ({sc.duration:g} s, uniform disturbance in
[-{sc.disturbance_amplitude:g}, {sc.disturbance_amplitude:g}] N m per joint redrawn every 0.01 s with seed {opts.seed},
load doubled at {sc.load_time:g} s, phi(0) = {phi0} rad) on the fast engine
(closed loop compiled with CasADi, RK4 step {sc.step:g} s, logged every {sc.log_interval:g} s). Metrics after
convergence start at t = {sc.convergence_time:g} s (assumed); chattering is measured on the logging grid.
ASSC uses the paper's gains and the assumed adaptation gain F = {assc_gains.F:g}; ASC uses the same gains and a
constant switching gain beta0 = K2 = 0.5 N m (assumed).

{
        markdown_table(
            [
                "controller",
                "law",
                "RMS abs(e) [rad]",
                "max abs(e) after [rad]",
                "max abs(ebar) after [rad]",
                "max Cartesian error after [mm]",
                "torque TV [N m/s]",
                "energy > cutoff",
                "peak tau [N m]",
                "control energy",
                "diverged",
            ],
            comp_rows,
        )
    }

Over {len(opts.batch_seeds)} disturbance seeds (fast engine, {batch_where}: {stats["assc"]["wall_s"]:.1f} s for ASSC,
{stats["asc"]["wall_s"]:.1f} s for ASC): mean RMS abs(e) ASSC {stats["assc"]["rms"]:.4g} vs ASC {
        stats["asc"]["rms"]:.4g} rad,
mean max abs(e) after convergence ASSC {stats["assc"]["max_after"]:.3g} vs ASC {stats["asc"]["max_after"]:.3g} rad,
mean torque total variation ASSC {stats["assc"]["tv"]:.4g} vs ASC {stats["asc"]["tv"]:.4g} N m/s.

**Engines.** The fast engine is checked against the reference engine (NumPy laws, Pinocchio ABA, Newton-IK
reference) over 1 s; computed torque without disturbance is smooth and must agree to rounding, the switching
laws to the integration error:

{
        markdown_table(
            [
                "controller",
                "max abs(phi_fast - phi_ref) [rad]",
                "largest metric difference (relative)",
                "real-time factor fast",
                "real-time factor reference",
            ],
            check_rows,
        )
    }

Compile time of a fast engine on first use: up to {fast_compile:.2f} s (then cached on disk). Step-size study
(step h against h/2 on the full scenario, largest relative difference of the headline metrics; target 5 %):

{markdown_table(["controller", "h [s]", *study.headline], step_rows)}

{_step_sentence(steps, ev)}
{_gain_paragraph(study, sc, ctx.robot)}
![fig6]({figs["fig6"]})
![fig7]({figs["fig7"]})
![fig8]({figs["fig8"]})
![fig9]({figs["fig9"]})
![fig10]({figs["fig10"]})
![fig11]({figs["fig11"]})
![fig12]({figs["fig12"]})
![fig13]({figs["fig13"]})
"""
    return Section(
        key="simulation",
        title=f"Closed-loop simulation{on}: Figs. 6-13" + (" (their counterparts)" if other else ""),
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "runs": {n: r.summary() for n, r in runs.items()},
            "batch": {"seeds": list(opts.batch_seeds), **stats, "assc_better_after_fraction": better_after},
            "engine_check": {n: dataclasses.asdict(c) for n, c in checks.items()},
            "step_study": {n: dataclasses.asdict(s) for n, s in steps.items()},
            "evidence": ev.to_dict(),
            **_gain_results(study),
        },
        figures=list(figs.values()),
    )


def _step_sentence(steps: dict[str, Any], ev: Any) -> str:
    """What the step-size study says, from its numbers: which controllers' metrics agree with half the step to
    within 5 %, and for those that do not, ASC's errors at h, h/2 and h/4 (the discrete-time chattering of its
    sgn term halves with the step)."""
    within = [n.upper() for n, st in steps.items() if st.worst <= 0.05]
    beyond = [n.upper() for n, st in steps.items() if not st.worst <= 0.05]
    text = ""
    if within:
        text += f"{' and '.join(within)}'s metrics agree with half the step to within 5 %. "
    if beyond:
        text += f"{' and '.join(beyond)}'s do not"
        by_step = getattr(ev, "asc_max_after_by_step", None) or {}
        if "ASC" in beyond and by_step and all(v is not None for v in by_step.values()):
            errs = ", ".join(f"{v:.3g} rad at h = {k} s" for k, v in by_step.items())
            text += (
                f": ASC's post-convergence error is the discrete-time chattering of its sgn term (beta0 = K2 covers "
                f"the disturbance bound per joint, so in continuous time it would slide exactly) and shrinks with "
                f"the step ({errs}), see the claim sim.assc_tracks_better"
            )
        text += "."
    return text.strip()


def _gain_paragraph(study: Any, sc: Any, robot: Any) -> str:
    """The gain rule's paragraph: rho, and the paper's gains against the gains times rho on the scenario's seed."""
    g = study.gain_study
    if "rho" not in g:
        return ""
    rows = []
    runs = {"ASSC (paper's gains)": study.runs["assc"], "ASC (paper's gains)": study.runs["asc"], **g["runs"]}
    for label, run in runs.items():
        m = run.metrics
        rows.append(
            [
                label,
                f"**diverged** at {run.result.diverged_at:.3g} s" if run.result.diverged else "bounded",
                "n/a" if m.max_error_after_convergence is None else f"{m.max_error_after_convergence:.3g}",
                f"{m.rms_error:.3g}",
                f"{m.peak_torque:.3g}",
            ]
        )
    return (
        f"\n**Gains and the step.** rho = lambda_min(M(home)) / (K h) = {g['rho']:.3g} on {robot.name} (the paper's "
        f"K, h = {sc.step:g} s): the factor that brings K h / lambda_min(M) to 1, a third of RK4's real-axis limit, "
        "for the lightest mode at the home pose (the paper's scalar K acts on every joint alike, so the lightest "
        "joint caps it). The same laws with K, K2 and ASC's beta0 times rho, every other gain the paper's, on the "
        "scenario's seed:\n\n"
        + markdown_table(
            ["controller", "status", "max norm(e) after [rad]", "RMS norm(e) [rad]", "peak abs(tau) [N m]"], rows
        )
        + "\n"
    )


def _gain_results(study: Any) -> dict[str, Any]:
    g = study.gain_study
    if "rho" not in g:
        return {}
    runs = g.get("runs", {})
    return {"gain_scale": {"rho": g["rho"], "runs": {k: r.summary() for k, r in runs.items()}}}
