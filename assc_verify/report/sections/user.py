"""The section of the user's own claims: every part registered with :func:`assc_verify.claims.register_part`
(or ``--part FILE.py:NAME``), its evidence measured on the report's robot and its claims judged by their rules."""

from __future__ import annotations

import dataclasses
from typing import Any

from assc_verify.report.common import ReportContext, Section, markdown_table
from assc_verify.report.sentences import render


def _as_dict(ev: Any) -> Any:
    if dataclasses.is_dataclass(ev) and not isinstance(ev, type):
        return dataclasses.asdict(ev)
    return ev


def user_claims_section(ctx: ReportContext, measured: list[tuple[Any, Any]]) -> Section:
    """Your own claims: each registered part's evidence on the report's robot (``measured``: (part, evidence)
    pairs), judged by its claims' rules."""
    claims, rows, results = [], [], {}
    for part, ev in measured:
        judged = render(part, ev)
        claims += judged
        rows += [
            [c.id, c.where, c.verdict, ", ".join(s.reads) or "-"] for c, s in zip(judged, part.claims, strict=False)
        ]
        results[part.name] = {"title": part.title, "evidence": _as_dict(ev)}
    md = (
        "Claims registered with `assc_verify.claims.register_part` (or `--part FILE.py:NAME`), each part's evidence "
        f"measured on {ctx.robot.name} at the assumed values' defaults and judged by its claims' own rules.\n\n"
        + markdown_table(["id", "where", "verdict", "reads"], rows)
        + "\n"
    )
    return Section("user", "Your own claims", claims, md, results)
