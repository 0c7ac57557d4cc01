"""The stability section: the UUB constants, the counterexample searches, the equations, the sampled-data limit."""

from __future__ import annotations

from typing import Any

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    bound_text,
    markdown_table,
)
from assc_verify.report.sentences import render


def stability_section(ctx: ReportContext, res: Any) -> Section:
    """Sec. 2.4: constants, the searches, the displayed steps, the sampled-data limit (``res``:
    :func:`assc_verify.claims.stability.evidence`)."""
    out, progress = ctx.out, ctx.progress
    from assc_verify.claims import stability

    d = res.to_dict()
    plant = (
        "the real\neq. 18 model"  # the paper's report's line as it was
        if ctx.opts.robot is None
        else f"{ctx.robot.name}'s own dynamics model ({ctx.robot.dynamics.name}, {ctx.robot.n} joints)"
    )
    lead = (
        f"The Lyapunov function (12) and its derivative are evaluated exactly along the true closed loop ({plant}, "
        "the ASSC law the simulations run, the ideal weights), not from the paper's inequality chain."
    )
    progress("  drawing the stability figures")
    figs = {"regions": figures.lyapunov_regions(d, out / "stability_regions.png").name}
    if res.sampled is not None:
        figs["sampled"] = figures.sampled_radius(d["sampled"], out / "stability_sampled_radius.png").name
    if res.horizon is not None:
        figs["horizon"] = figures.weights_horizon(d["long_horizon"], out / "stability_weights_horizon.png").name
    if res.certified is not None:
        figs["certified"] = figures.certified_paving(d, out / "stability_certified.png").name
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
{lead}
Operating domain (assumed): the reference's 50 s with abs(e_i) <= {c.domain["e_max"]:g} rad and
abs(de_i) <= {c.domain["de_max"]:g} rad/s.

{markdown_table(["quantity", "value", "how"], rows)}

Searches: hypothesis, {res.examples} examples per claim, targeted at large dL/dt and shrunk to a minimal example
(total {res.wall_time_s:.0f} s with the sampled-data study).

![regions]({figs["regions"]})
"""
    if res.certified is not None:
        md += _certified_markdown(res, figs["certified"])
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


def _certified_markdown(res: Any, figure: str) -> str:
    """The certified constants as a table of [found, certified] brackets, with what the certificate assumes."""
    cert = res.certified
    e, k = cert.eps_m, cert.skew

    def how(r: Any) -> str:
        return f"{r.boxes} boxes, {r.wall_time_s:.1f} s" + ("" if r.converged else ", budget ran out")

    rows = [
        ["eps_m [N m]", f"{e.found:.5g}", bound_text(e.bound, 5, up=True), f"{e.gap:.1%}", how(e)],
        ["||dM/dt - 2C + (dM/dt - 2C)^T||_F [kg m^2/s]", f"{max(k.found, 0.0):.2g}", bound_text(k.bound, 3, up=True),
         "-", how(k)],
        ["beta of the fuzzy gain [N m]", "-", bound_text(cert.beta_floor, 5, up=False) + " (lower)", "-",
         "the table's smallest knot"],
        ["beta condition eps_m + b_d [N m]", f"{e.found + cert.b_d:.5g}", bound_text(cert.beta_condition, 5, up=True),
         "-", "arb arithmetic"],
        ["eta1' for beta >= the condition", f"{res.constants.eta1:.5g}", bound_text(cert.eta1_proof, 5, up=True),
         "-", "the chain"],
        ["eta1' for the fuzzy gain", f"{cert.eta1_found:.5g}", bound_text(cert.eta1_fuzzy, 5, up=True), "-",
         "the chain"],
        ["eta2' (s != 0), beta >= condition / fuzzy", "-",
         f"{bound_text(cert.eta2_proof, 4, up=True)} / {bound_text(cert.eta2_fuzzy, 4, up=True)}", "-", "the chain"],
    ]  # fmt: skip
    md = (
        "\n**Certified, not only searched.** Interval branch and bound on arb balls (outward rounding) over the "
        "operating domain's (t, e, de) box; each row gives the found value (attained at a point) and the certified "
        "bound (no point of the box goes past it). The decrease is certified by the inequality chain of the proof "
        "with these constants (the state has 31 dimensions, too many for a branch and bound on dL/dt itself), "
        "the skew-symmetry of dM/dt - 2C not assumed but bounded. It assumes the domain, eq. (18) with the nominal "
        "parameters, ||tau_d|| <= b_d and the fitted W; it certifies the fuzzy gain the law computes from its "
        "table, not the exact centroid. The enclosures of eps_m's expression assume, per operation met: "
        f"{e.assumptions}.\n\n" + markdown_table(["constant", "found", "certified", "gap", "how"], rows)
    )
    if cert.box is not None:
        b = cert.box
        md += (
            f"\n\nA certified box of counterexamples (fuzzy gain): around the search's state, {b.radius:.2g} of the "
            f"domain's scales wide on every side, ||s|| in [{bound_text(b.s_norm[0], 4, up=False)}, "
            f"{bound_text(b.s_norm[1], 4, up=True)}] > eta1 = {b.eta1:.4g} and dL/dt in "
            f"[{bound_text(b.dLdt[0], 3, up=False)}, {bound_text(b.dLdt[1], 3, up=True)}] > 0 on the whole box."
        )
    return md + f"\n\n![certified]({figure})\n"
