"""The simulation section: every controller on the paper's scenario, the seeded runs, the engines compared."""

from __future__ import annotations

import dataclasses
from typing import Any

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    markdown_table,
)
from assc_verify.report.sentences import render
from assc_verify.report.sentences.beyond import fmt


def simulation_section(ctx: ReportContext, study: Any) -> Section:
    """Closed-loop runs of every controller on the paper's scenario; Figs. 6-13; engine and step checks
    (``study``: :func:`assc_verify.claims.simulation.measure` with its extras)."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    from assc_verify.claims import simulation
    from assc_verify.claims.assumptions import Inputs
    from assc_verify.control import make_controller

    inputs = Inputs()
    sc = inputs.scenario(seed=opts.seed)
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
        "fig6": figures.weights(a, out / "fig06_weights_assc.png", "Fig. 6: weights of ASSC").name,
        "fig7": figures.approximation(
            a, err, out / "fig07_approximation_error.png", "Fig. 7: approximation error of ASSC"
        ).name,
        "fig8": figures.tracking_errors(
            a, out / "fig08_tracking_errors_assc.png", "Fig. 8: tracking errors of ASSC"
        ).name,
        "fig9": figures.tracking_errors(
            b, out / "fig09_tracking_errors_asc.png", "Fig. 9: tracking errors of ASC"
        ).name,
        "fig10": figures.workspace_tracking(paths, t, 0.0, out / "fig10_workspace_whole_run.png").name,
        "fig11": figures.workspace_tracking(
            paths, t, sc.convergence_time, out / "fig11_workspace_after_convergence.png"
        ).name,
        "fig12": figures.control_torques(
            a, out / "fig12_control_inputs_assc.png", "Fig. 12: control inputs of ASSC"
        ).name,
        "fig13": figures.control_torques(
            b, out / "fig13_control_inputs_asc.png", "Fig. 13: control inputs of ASC"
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
    md = f"""
Every controller runs on the paper's scenario (50 s, uniform disturbance in [-0.5, 0.5] N m per joint redrawn
every 0.01 s with seed {opts.seed}, load doubled at 30 s, phi(0) = (0.01, 0.01, 0.01) rad) on the fast engine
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

ASSC's metrics agree with half the step to well within 5 %. ASC's post-convergence errors do not: they are the
discrete-time chattering of its sgn term (beta0 = 0.5 N m covers the disturbance bound per joint, so in continuous
time it would slide exactly) and halve with the step, see the claim sim.assc_tracks_better.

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
        title="Closed-loop simulation: Figs. 6-13",
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "runs": {n: r.summary() for n, r in runs.items()},
            "batch": {"seeds": list(opts.batch_seeds), **stats, "assc_better_after_fraction": better_after},
            "engine_check": {n: dataclasses.asdict(c) for n, c in checks.items()},
            "step_study": {n: dataclasses.asdict(s) for n, s in steps.items()},
            "evidence": ev.to_dict(),
        },
        figures=list(figs.values()),
    )


# ----------------------------------------------------------------------------- on another robot
RUN_HEADER = [
    "controller",
    "status",
    "max ||e|| [rad]",
    "RMS ||e|| [rad]",
    "max tool error [mm]",
    "peak |tau| [N m]",
    "torque TV [N m/s]",
]


def robot_simulation_section(ctx: ReportContext, study: Any) -> Section:
    """The paper's scenario on another robot: ASSC and ASC with the paper's gains and with scaled gains, and CTC,
    along the paper's circle moved to its tool; is it bounded, does ASSC track better than ASC? (``study``:
    :func:`assc_verify.claims.beyond.measure_simulation`)"""
    from assc_verify.claims import beyond

    robot, out = ctx.robot, ctx.out
    runs, sc, rho = study.runs, study.scenario, study.evidence.gain_scale
    stem = beyond.stem(robot)
    fig_e = figures.robot_error_norms(runs, out / f"{stem}_errors.png", f"{robot.name}: tracking error").name
    fig_p = figures.robot_tool_paths(
        study.tool_paths,
        study.circle_points,
        out / f"{stem}_tool_paths.png",
        f"{robot.name}: tool after the load change",
    ).name
    rows = []
    for label, run in runs.items():
        m = run.metrics
        cart = m.max_cartesian_error_after_convergence
        rows.append(
            [
                label,
                f"**diverged** at {run.result.diverged_at:.3g} s" if run.result.diverged else "bounded",
                fmt(m.max_error_after_convergence),
                f"{m.rms_error:.3g}",
                "n/a" if cart is None else f"{cart * 1e3:.3g}",
                f"{m.peak_torque:.3g}",
                "n/a" if m.chattering_tv is None else f"{m.chattering_tv:.4g}",
            ]
        )
    own: list[Any] = []
    if study.paper is not None:  # the paper's claims asked of this robot, before the ones of its own scenario
        from assc_verify.claims import simulation
        from assc_verify.claims.assumptions import Inputs

        own = render(simulation.PART, study.paper, Inputs().rules(), {})
    claims = own + render(beyond.simulation_part(robot), study.evidence, None, {"errors": fig_e})
    md = f"""The paper's scenario: {sc.duration:g} s, disturbance +/- {sc.disturbance_amplitude:g} N m per joint, masses
and inertias x{sc.load_factor:g} at {sc.load_time:g} s; errors after {sc.convergence_time:g} s. The controllers are the
library's n-joint laws: ASSC's synchronisation error runs around the ring of {robot.n} joints and its RBF network has
7 x {robot.n} weights. Gain rule for the scaled runs: K, K2 and ASC's beta0 times rho = lambda_min(M(home)) / (K h)
= {rho:.3g}, the largest factor with K h / lambda_min(M) <= 1 at the paper's step h (a third of RK4's stability
limit); the paper's scalar K acts on the lightest joint too, which caps it. Every other gain is the paper's.

{markdown_table(RUN_HEADER, rows)}

![errors]({fig_e})

![tool]({fig_p})
"""
    results = {
        "gain_scale": rho,
        "runs": {k: {kk: v for kk, v in r.summary().items() if kk != "metrics"} for k, r in runs.items()},
        "paper_claims_evidence": None if study.paper is None else study.paper.to_dict(),
    }
    if study.paper is not None:
        md += (
            f"\nThe paper's simulation claims (`sim.*`) are asked of {robot.name} on the paper's own scenario (50 s, "
            f"the load change at 30 s, errors after 10 s) with {study.paper.n_seeds} disturbance seeds for ASSC and "
            "ASC, along its task, with the paper's gains; the engine cross-check and the step study are the paper's "
            "robot's.\n"
        )
    return Section("simulation", f"Simulation on {robot.name}", claims, md, results, [fig_e, fig_p])
