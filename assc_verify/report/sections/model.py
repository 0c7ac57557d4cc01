"""The model section: eq. (18) against the URDF in Pinocchio, Properties 1 and 2, MuJoCo as a third engine."""

from __future__ import annotations

from typing import Any

import numpy as np

from assc_verify.report import figures
from assc_verify.report.common import (
    LINK_HEADER,
    ReportContext,
    Section,
    bound_text,
    fmt_angles,
    fmt_g,
    markdown_table,
)
from assc_verify.report.sentences import render


def model_section(ctx: ReportContext, study: Any) -> Section:
    """The robot's closed form against its URDF in Pinocchio; Properties 1 and 2 (``study``:
    :func:`assc_verify.claims.model.measure`): eq. (18) with its plug-in's extras on the paper's robot (the
    realisation of the kappas, the certified Property 1, the skew path and the eigenvalue landscape), the robot's
    own dynamics model asked the same claims on any other."""
    from assc_verify.claims import model

    if study.params is None:
        return _own_model(ctx, study)
    out, progress = ctx.out, ctx.progress
    ev, params, sp, land = study.evidence, study.params, study.skew_path, study.landscape
    cc, cert = ev.crosscheck, ev.certified
    progress("  drawing the model figures")
    figs = {
        "errors": figures.crosscheck_errors(cc, out / "model_crosscheck_errors.png").name,
        "skew": figures.skew_path(sp, out / "model_skew_along_path.png").name,
        "landscape": figures.eigen_landscape(land, cc.property1, out / "model_eigen_landscape.png").name,
    }
    claims = render(model.PART, ev, None, figs)
    link_rows = [
        [
            link.name,
            fmt_g(link.mass),
            "(" + ", ".join(fmt_g(c, 3) for c in link.com) + ")",
            "(" + ", ".join(fmt_g(v) for v in np.diag(link.inertia)) + ")",
            f"{eig:.2e}",
        ]
        for link, eig in study.links
    ]
    s2zz = 0.5 * (params.kappa6 - params.kappa3)
    s3zz = 0.5 * (params.kappa7 - params.kappa4)
    mj_md, mj_results = _mujoco_paragraph(study.mujoco)

    term_rows = [
        [n, f"{t.max_abs_err:.2e}", f"{t.max_rel_err:.2e}", fmt_g(t.scale), "yes" if t.agree else "**no**"]
        for n, t in cc.terms.items()
    ]
    p1 = cc.property1
    coriolis_md = "" if cert.c_C is None else coriolis_sentence(cert)
    p1_rows = property1_rows(p1, cert)
    md = f"""
The paper's closed form (eq. 18, absolute angles phi) is compared with the rigid-body dynamics that
Pinocchio computes from `urdf/scorbot_er.urdf` (relative joint angles q, phi = T q with phi3 = q2 + q3).
{cc.samples} samples (seed {cc.seed}) are drawn uniformly in the joint box
q in {fmt_angles(cc.q_lower)} .. {fmt_angles(cc.q_upper)} rad and
abs(dq_i), abs(ddq_i)/10 <= {cc.velocity_limit[0]:g}. A term agrees when its largest error is at most
{cc.tolerance.rtol:g} of its largest magnitude (rounding is ~1e-16; a 1 % inertial or 1 mm geometric change
gives ~1e-4 or more).

{markdown_table(["term", "max abs error", "max rel error", "scale", "agrees"], term_rows)}

Verdict of the comparison: **{"all terms agree" if cc.agree else "disagree: " + ", ".join(cc.disagreeing)}**
(wall time {cc.wall_time_s:.2f} s).

![errors]({figs["errors"]})

**Properties of both models.** M symmetric: paper {cc.symmetric["paper"]}, URDF {cc.symmetric["urdf"]};
positive definite at every sample: paper {cc.positive_definite["paper"]}, URDF {cc.positive_definite["urdf"]}.
Skew-symmetry of dM/dt - 2C (Property 2): max abs(N + N^T) = {cc.skew_paper.max_abs:.1e} for eq. (18)
(dM/dt by CasADi automatic differentiation) and {cc.skew_urdf.max_abs:.1e} for the URDF (dM/dt from
Pinocchio's RNEA derivatives); central finite differences of M agree with both exact dM/dt to
{max(cc.skew_paper.fd_max_err, cc.skew_urdf.fd_max_err):.1e}. The paper's C is the Christoffel-symbol matrix of
its own M: {cc.christoffel_paper.holds} (max difference {cc.christoffel_paper.max_abs_diff:.1e}); so is
Pinocchio's: {cc.christoffel_urdf.holds}. Property 2 depends on that choice: the factorisation
C_alt = dM/dt - (d(M dphi)/dphi)^T / 2 gives the same C dphi, but dM/dt - 2 C_alt is not skew
(max {sp.alternative.max():.3g} along the path below). G is the gradient of a potential: {cc.gravity.is_gradient}
(Jacobian asymmetry {cc.gravity.curl_max:.1e}, loop integrals {cc.gravity.loop_integral_max:.1e} J), and
of the URDF's potential energy: {cc.gravity.matches_urdf_potential}.

![skew]({figs["skew"]})

{mj_md}

**Property 1** over the joint box (grid {p1.grid}x{p1.grid} over (q2, q3), refined by IPOPT; eq. (18)
does not depend on phi1; "where" is phi in rad). A found extreme bounds the true one from inside only; the
certified column is a sound bound from the other side: a branch and bound over the joint box on interval
enclosures of M (arb balls, outward rounding; Weyl's inequality on the interval matrix, the midpoint's
eigenvalue certified by an interval Cholesky factor) and of ||G||^2, closed to a relative gap of
{max(cert.m_min.gap, cert.m_max.gap, cert.b_G.gap):.1%} ({cert.m_min.boxes + cert.m_max.boxes + cert.b_G.boxes}
boxes). M is proven positive definite over the whole box
(lambda_min >= {bound_text(cert.m_min.bound, 5, up=False)} kg m^2).{coriolis_md} All certified constants:
{cert.wall_time_s:.1f} s. The enclosures assume, per operation met in M, G and C:
{cert.assumptions}.

{markdown_table(["constant", "value (found)", "certified", "unit", "where (phi)"], p1_rows)}

C is linear in dphi, so a constant b_C exists only on a bounded velocity set; the velocity box used here
is the URDF's rate limit (assumed).

![landscape]({figs["landscape"]})

**The URDF's realisation of the kappas.** The map from link masses, centres of mass and inertias to the
kappas is in `assc_verify/robots/scorbot/realisation.py`; the free choices are listed as assumed below. The paper's
table forces the second moment of each arm link across its plane to vanish:
S2zz = (kappa6 - kappa3)/2 = {s2zz:.3g} and S3zz = (kappa7 - kappa4)/2 = {s3zz:.3g} kg m^2, i.e. all mass of
the upper arm and forearm in the plane of the link axis and the pitch axis. Such links are physically possible
only on the boundary of the consistent set (smallest pseudo-inertia eigenvalue zero):

{markdown_table(LINK_HEADER, link_rows)}
"""
    return Section(
        key="model",
        title="Dynamic model: eq. (18), Properties 1 and 2",
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "crosscheck": cc.to_dict(),
            "property1_certified": cert.to_dict(),
            "skew_path_max": {
                "paper": float(sp.paper.max()),
                "urdf": float(sp.urdf.max()),
                "alternative": float(sp.alternative.max()),
            },
            "mujoco": mj_results,
        },
        figures=list(figs.values()),
    )


def coriolis_sentence(cert: Any) -> str:
    """How c_C was certified: the search over the joints and the sphere of rates, and the one over the joints
    alone (the unfolding U = [C(phi, e_1) ... C(phi, e_n)], ||C(phi, u)|| <= ||U||_2), whose bound is kept
    where it is the smaller."""
    c, u, sphere = cert.c_C, cert.c_C_unfolded, cert.c_C_sphere
    n = len(cert.q_lower)
    md = (
        f" c_C is certified over the joint box and the unit sphere of rates (the rate as {n - 1} "
        f"angle{'' if n == 2 else 's'}, split with "
        "the joints; Weyl's bound on the interval matrix of C, its singular values certified)"
    )
    if u is None or sphere is None:
        return md + (
            f": {c.boxes} boxes leave a gap of {c.gap:.0%}, the bound being first order in the joints and the angles "
            "together."
        )
    return md + (
        f", which gives the found value and, after {sphere.boxes} boxes, the bound "
        f"{bound_text(sphere.bound, 5, up=True)}; and over the joints alone, "
        f"without the angles: for unit u, ||C(phi, u)|| <= ||[C(phi, e_1) ... C(phi, e_{n})]||_2 (C is linear in "
        f"the rate), whose largest value over the box is certified <= {bound_text(u.bound, 5, up=True)} in {u.boxes} "
        f"boxes (the largest found is {fmt_g(u.found, 5)}: the unfolding's norm can exceed c_C, so its bound bounds "
        f"c_C but its found value does not). The smaller bound is kept: gap {c.gap:.0%}."
    )


def property1_rows(p1: Any, cert: Any) -> list[list[str]]:
    """Property 1's table: each constant found (with where), certified from the other side where ``cert`` (a
    :class:`~assc_verify.certify.property1.CertifiedProperty1`, or None) has it, its unit."""
    none = "not certified here"

    def certified(b: Any, up: bool, gap: bool = False) -> str:
        if cert is None or b is None:
            return none
        return f"{'<=' if up else '>='} {bound_text(b.bound, 5, up=up)}" + (f" (gap {b.gap:.0%})" if gap else "")

    c_C = None if cert is None else cert.c_C
    return [
        ["m_min = min lambda_min(M)", fmt_g(p1.m_min.value, 5), certified(cert and cert.m_min, False), "kg m^2",
         fmt_angles(p1.m_min.phi)],
        ["m_max = max lambda_max(M)", fmt_g(p1.m_max.value, 5), certified(cert and cert.m_max, True), "kg m^2",
         fmt_angles(p1.m_max.phi)],
        ["c_C = max ||C|| / ||dphi||", fmt_g(p1.c_C.value, 5), certified(c_C, True, gap=True), "kg m^2",
         fmt_angles(p1.c_C.phi)],
        [f"b_C = max ||C||, abs(dq_i) <= {max(p1.velocity_box):g} rad/s", fmt_g(p1.b_C.value, 5), none, "kg m^2/s",
         fmt_angles(p1.b_C.phi)],
        ["b_G = max ||G||", fmt_g(p1.b_G.value, 5), certified(cert and cert.b_G, True), "N m", fmt_angles(p1.b_G.phi)],
    ]  # fmt: skip


def _certified_paragraph(cert: Any, why_not: str) -> str:
    """Another robot's certified Property 1 in prose: each bracket with its boxes, whether it closed, the time."""
    if cert is None:
        return f"Property 1 is not certified here: {why_not}." if why_not else "Property 1 is not certified here."
    parts = []
    for key, b in (("m_min", cert.m_min), ("m_max", cert.m_max), ("b_G", cert.b_G), ("c_C", cert.c_C)):
        if b is None:
            continue
        up = b.sense == "max"  # the certified side printed outward, so that the printed bracket still holds
        side = bound_text(b.bound, 5, up=up)
        lo, hi = (fmt_g(b.found, 5), side) if up else (side, fmt_g(b.found, 5))
        state = "closed" if b.converged else "budget spent"
        parts.append(f"{key} in [{lo}, {hi}] ({b.boxes} boxes, gap {b.gap:.1%}, {state})")
    return (
        "**Certified from the other side.** The same branch and bound as on the paper's robot, over the joint box "
        f"{fmt_angles(cert.q_lower)} .. {fmt_angles(cert.q_upper)} rad (interval enclosures of the robot's CasADi "
        "model; each bracket, [certified, found] for a least value and [found, certified] for a largest, holds the "
        "true constant): "
        + "; ".join(parts)
        + f"; {cert.wall_time_s:.1f} s in all."
        + ("" if cert.c_C is None else coriolis_sentence(cert))
        + f" Expressions enclosed: {cert.terms}. The enclosures assume, per operation met: {cert.assumptions}."
    )


def _mujoco_paragraph(checks: dict[str, Any] | None) -> tuple[str, dict[str, Any]]:
    """MuJoCo's M and bias forces against Pinocchio's and each robot's own model, or why not."""
    if checks is None:
        return (
            '**A third engine.** MuJoCo is not installed (`pip install -e ".[mujoco]"`), so its cross-check is '
            "left out.",
            {"installed": False},
        )
    rows: list[list[Any]] = []
    results: dict[str, Any] = {"installed": True}
    for name, (robot, c) in checks.items():
        if isinstance(c, str):  # MuJoCo refuses the model: a finding about it, said in the table
            results[name] = {"refused": c}
            rows.append([f"{robot.name} ({robot.n} joints)", "refused", c, "-"])
            continue
        results[name] = c.to_dict()
        model = "eq. (18) through T" if name == "scorbot" else "CasADi recursion"
        rows.append(
            [
                f"{robot.name} ({robot.n} joints)",
                f"{max(c.max_rel['M'], c.max_rel['bias'], c.max_rel['G']):.1e}",
                f"{max(c.max_rel_model.values()):.1e} ({model})",
                "yes" if c.agree else "**no**",
            ]
        )
    md = f"""**A third engine.** MuJoCo reads the same URDF files with its own importer and computes M (CRB) and the
bias forces C dq + G (RNE) with its own code. Visual, collision, `<dynamics>` and `<mimic>` tags are removed
before import, fixed-joint bodies are fused (`fusestatic`), inertias are taken as written
(`balanceinertia="false"`) and the Panda's locked fingers become fixed joints (`assc_verify/model/mujoco_check.py`).
At 200 random states each, largest error relative to each term's largest entry (agreement: all below
{max((c.rtol for _, c in checks.values() if not isinstance(c, str)), default=0.0):g}):

{markdown_table(["robot", "MuJoCo vs Pinocchio", "MuJoCo vs the robot's model", "agree"], rows)}
"""
    return md.strip(), results


def _own_model(ctx: ReportContext, study: Any) -> Section:
    """The model claims on a robot whose closed form is its own dynamics model (no eq. (18) table to realise)."""
    from assc_verify.claims import model

    robot, out = ctx.robot, ctx.out
    ev = study.evidence
    cc = ev.crosscheck
    ctx.progress("  drawing the model figure")
    figs = {"errors": figures.crosscheck_errors(cc, out / "model_crosscheck_errors.png").name}
    claims = render(model.PART, ev, None, figs)
    mj_md, mj_results = _mujoco_paragraph(study.mujoco)
    term_rows = [
        [n, f"{t.max_abs_err:.2e}", f"{t.max_rel_err:.2e}", fmt_g(t.scale), "yes" if t.agree else "**no**"]
        for n, t in cc.terms.items()
    ]
    p1_header = ["constant", "value (found)", "certified", "unit", "where (phi)"]
    p1_table = markdown_table(p1_header, property1_rows(cc.property1, ev.certified))
    md = f"""The paper's model claims, asked of {robot.name}'s own dynamics model ({cc.extra["model"]}) against the
rigid-body dynamics of its URDF in Pinocchio, with the same cross-check as eq. (18) on the paper's robot: at
{cc.samples} seeded samples of its joint box (a joint without limits over one turn) and its rate limits, exact
derivatives by CasADi's automatic differentiation of the model. Eq. (18), its parameter table and the
realisation of the kappas are the paper's robot's (its plug-in's); here Property 1's found constants are the
extremes over the samples ({cc.extra["property1_method"]}), which bound the true ones from inside only.

{markdown_table(["term", "max abs error", "max rel error", "scale", "agree"], term_rows)}

![errors]({figs["errors"]})

{_certified_paragraph(ev.certified, ev.uncertified)}

{p1_table}

{mj_md}
"""
    return Section(
        key="model",
        title=f"Dynamic model of {robot.name}: its own model, Properties 1 and 2",
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "crosscheck": cc.to_dict(),
            "property1_certified": None if ev.certified is None else ev.certified.to_dict(),
            "property1_uncertified": ev.uncertified,
            "mujoco": mj_results,
        },
        figures=list(figs.values()),
    )
