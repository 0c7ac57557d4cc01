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
    v = ev.validation
    claims = render(parameters.PART, ev)
    base_rows = [[k, f"{x:.6g}"] for k, x in v["base_parameters"].items() if abs(x) > 1e-12]
    link_rows = [
        [link.name, f"{link.mass:.4g}", f"{link.min_pseudo_inertia_eig:.2e}", link.verdict] for link in audit.links
    ]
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
