"""The parameters section: the kappas as a rigid body (fit, consistency, rotor inertias, the URDF's audit)."""

from __future__ import annotations

from typing import Any

from assc_verify.report.common import (
    ReportContext,
    Section,
    markdown_table,
)
from assc_verify.report.sentences import render


def parameters_section(ctx: ReportContext, study: Any) -> Section:
    """The paper's kappa table judged: rigid-body fit, identifiability, physical consistency, rotor inertias
    (``study``: :func:`assc_verify.claims.parameters.measure`)."""
    from assc_verify.claims import parameters

    ev, audit = study.evidence, study.audit
    link_rows = [
        [link.name, f"{link.mass:.4g}", f"{link.min_pseudo_inertia_eig:.2e}", link.verdict] for link in audit.links
    ]
    if ev is None:  # a robot whose model is its URDF's: the paper's table is the Scorbot plug-in's
        robot = ctx.robot
        bad = [a for a in audit.links if a.verdict.startswith("inconsistent")]
        used = (
            "\n\nLinks that no rigid body can have (the audit's test), used as given: "
            + "; ".join(f"{a.name} ({a.verdict.removeprefix('inconsistent: ')})" for a in bad)
            + "."
            if bad
            else ""
        )
        md = f"""
The paper's parameter claims (`params.*`) ask whether its printed table (the kappas after eq. (18)) is a rigid
body of solid links of the Scorbot's size. That table is the paper's robot's (the Scorbot plug-in's model);
{robot.name}'s model is its URDF's rigid bodies, so there is no table to ask it of, and the claims are not
judged here. What applies to any URDF is the audit of its links (is each link's inertia one a rigid body can
have: the pseudo-inertia matrix positive definite):

{markdown_table(["link", "mass [kg]", "min eig pseudo-inertia", "verdict"], link_rows)}{used}
"""
        return Section(
            key="parameters",
            title=f"{robot.name}'s links: the URDF's audit (the paper's parameter table is the Scorbot's)",
            claims=[],
            markdown=md.strip() + "\n",
            results={"validate_params": None, "audit": audit.to_dict()},
            figures=[],
        )
    v = ev.validation
    claims = render(parameters.PART, ev)
    base_rows = [[k, f"{x:.6g}"] for k, x in v["base_parameters"].items() if abs(x) > 1e-12]
    c = v["consistency"]
    md = f"""
Pinocchio's joint-torque regressor of the URDF's structure, stacked at seeded random states and fitted to the
closed form's torques: relative residual {v["regressor_residual"]:.2e}; numerical rank {v["rank"]} of
{v["n_parameters"]} (base parameters by QR with column pivoting). The non-zero base parameters and their values:

{markdown_table(["base parameter (body moved by joint . parameter)", "value"], base_rows)}

Consistency of the whole family of realisations (analytic reduction to one free mass, then a scan and a bounded
search): **{c["outcome"]}**: {c["meaning"]}. S2zz = {c["S2zz"]:.3g}, S3zz = {c["S3zz"]:.3g} kg m^2.

Audit of the library's URDF (each declared link):

{markdown_table(["link", "mass [kg]", "min eig pseudo-inertia", "verdict"], link_rows)}

Links inside boxes of the Scorbot's size (point masses, CasADi/IPOPT, several starts): realisable:
**{v["envelope_feasible"]}**; closest table's relative mismatch per kappa1..7:
{", ".join(f"{m:+.1%}" for m in v["kappa_mismatch"])}; smallest envelope that realises the table:
{v["smallest_envelope"].get("scale")} times the assumed one. With reflected rotor inertias added to kappa5..kappa7
the closest table misses by {", ".join(f"{m:+.1%}" for m in v["envelope_with_rotors"]["kappa_mismatch"])}.
"""
    return Section(
        key="parameters",
        title="The parameter table: rigid-body fit, identifiability, physical consistency",
        claims=claims,
        markdown=md.strip() + "\n",
        results={"validate_params": v, "audit": audit.to_dict()},
        figures=[],
    )
