"""The stability section: the UUB constants, the counterexample searches, the equations, the sampled-data limit."""

from __future__ import annotations

from typing import Any

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    markdown_table,
)
from assc_verify.report.sentences import render


def stability_section(ctx: ReportContext, res: Any) -> Section:
    """Sec. 2.4: constants, the searches, the displayed steps, the sampled-data limit (``res``:
    :func:`assc_verify.claims.stability.evidence`)."""
    out, progress = ctx.out, ctx.progress
    from assc_verify.claims import stability

    d = res.to_dict()
    progress("  drawing the stability figures")
    figs = {"regions": figures.lyapunov_regions(d, out / "stability_regions.png").name}
    if res.sampled is not None:
        figs["sampled"] = figures.sampled_radius(d["sampled"], out / "stability_sampled_radius.png").name
    if res.horizon is not None:
        figs["horizon"] = figures.weights_horizon(d["long_horizon"], out / "stability_weights_horizon.png").name
    claims = render(stability.PART, res, None, figs)
    c = res.constants
    rows = [
        ["ideal weights W", f"||W||_F = Wm = {c.Wm:.4g}", "least squares of psi by W^T h, truncated SVD"],
        ["RBF basis over the domain", f"cond {c.basis_condition:.2g}, rank {c.basis_rank}",
         f"7 broadcast centres nearly collinear (rcond {c.domain['fit_rcond']:g})"],
        ["fit residual", f"RMS {c.fit_rms:.3g} N m (psi RMS {c.psi_rms:.3g} N m)", "share of psi the network carries"],
        ["eps_m", f"{c.eps_m:.4g} N m (sample {c.eps_m_sample:.4g})", "max ||psi - W^T h||, sample then Powell search"],
        ["b_d", f"{c.b_d:.4g} N m", "||tau_d|| bound, uniform in [-0.5, 0.5] per joint"],
        ["beta the proof needs", f"{c.beta_proof:.4g} N m", "eps_m + b_d"],
        ["beta the fuzzy system gives", f"[{c.beta_range[0]:.3g}, {c.beta_range[1]:.3g}] N m", "K2 x centroid range"],
        ["eta1, eta2", f"{c.eta1:.4g}, {c.eta2:.4g}", "eqs. (16), (17)"],
        ["corrected eta1 (fuzzy beta)", f"{res.corrected_eta1:.4g}", "eta1 + (eps_m + b_d - beta_min) / lambda_min(K)"],
    ]  # fmt: skip
    md = f"""
The Lyapunov function (12) and its derivative are evaluated exactly along the true closed loop (the real
eq. 18 model, the ASSC law the simulations run, the ideal weights), not from the paper's inequality chain.
Operating domain (assumed): the reference's 50 s with abs(e_i) <= {c.domain["e_max"]:g} rad and
abs(de_i) <= {c.domain["de_max"]:g} rad/s.

{markdown_table(["quantity", "value", "how"], rows)}

Searches: hypothesis, {res.examples} examples per claim, targeted at large dL/dt and shrunk to a minimal example
(total {res.wall_time_s:.0f} s with the sampled-data study).

![regions]({figs["regions"]})
"""
    if "sampled" in figs:
        md += "\n![sampled](" + figs["sampled"] + ")\n"
    if "horizon" in figs:
        h = res.horizon
        md += (
            f"\n**The weights over a long horizon.** ASSC on the paper's scenario for {h.duration:g} s (the circle "
            f"repeated, its disturbance, the load change at 30 s), {len(h.seeds)} disturbance seeds, fast engine "
            f"({h.wall_time_s:.0f} s): ||W_hat||_F and the approximation error, each seed's largest values over the "
            f"{h.window:g} s from {h.start:g} s and over the last {h.window:g} s, and the drift of ||W_hat||_F (its "
            "least-squares slope after the early window's start).\n\n"
            + markdown_table(
                ["seed", "||W_hat||_F early / late", "||psi - psi_hat|| early / late [N m]", "drift per 100 s"],
                [
                    [
                        str(r.seed),
                        f"{r.weights_early:.3g} / {r.weights_late:.3g}",
                        f"{r.approx_early:.3g} / {r.approx_late:.3g}",
                        f"{r.drift_per_100s:.3g}",
                    ]
                    for r in h.seeds
                ],
            )
            + "\n\n![horizon]("
            + figs["horizon"]
            + ")\n"
        )

    return Section(
        key="stability",
        title="Stability (Sec. 2.4): UUB constants, Lyapunov derivative, sampled-data limit",
        claims=claims,
        markdown=md.strip() + "\n",
        results=d,
        figures=list(figs.values()),
    )


def robot_stability_section(ctx: ReportContext, stab: Any) -> Section:
    """Sec. 2.4 on another robot: the UUB constants of n-joint ASSC with the paper's gains, the proof's beta
    condition, and the search for dL/dt > 0 outside the bounds (``stab``: :func:`assc_verify.claims.beyond.
    stability_evidence`)."""
    from assc_verify.claims import beyond

    robot = ctx.robot
    claims = render(beyond.stability_part(robot), stab)
    md = f"""ASSC with the paper's gains, n = {robot.n}: W fitted on {int(stab.domain["samples"])} states of the domain
|e_i| <= {stab.domain["e_max"]:g} rad, |de_i| <= {stab.domain["de_max"]:g} rad/s; Wm = {stab.Wm:.4g}, eps_m >=
{stab.eps_m:.4g} N m (sampled), b_d = {stab.b_d:.4g} N m, eta1 = {stab.eta1:.4g}, eta2 = {stab.eta2:.4g}. Of
{stab.outside} random states outside the bounds, {stab.increasing_proof} have dL/dt > 0 with the proof's beta and
{stab.increasing_fuzzy} with the fuzzy beta; the local search reaches {stab.refined_dLdt_proof:.3g} and
{stab.refined_dLdt_fuzzy:.3g} W. The sampled-data limit and the displayed steps of the derivation are checked on the
paper's robot.
"""
    return Section("stability", f"Stability argument on {robot.name}", claims, md, stab.to_dict())
