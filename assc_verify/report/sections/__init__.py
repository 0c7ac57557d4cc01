"""The report's sections, one module per part of the paper, in the order they appear (:data:`SECTIONS`), on the
paper's robot and on any other (``assc-verify report --robot``): each renders what its part measured on the robot
in hand, and says so where a part only means something for the paper's robot (its parameter table).

Each section renders what the claims layer measured for it (:data:`assc_verify.claims.plan.MEASURES`): it draws
its figures and returns a :class:`~assc_verify.report.common.Section`, its claims, its Markdown and its
machine-readable results.  No section starts a simulation, a search or a solve.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from assc_verify.report.common import ReportContext, Section
from assc_verify.report.sections.embedded import embedded_section
from assc_verify.report.sections.experiment import experiment_section
from assc_verify.report.sections.model import model_section
from assc_verify.report.sections.parameters import parameters_section
from assc_verify.report.sections.simulation import simulation_section
from assc_verify.report.sections.stability import stability_section
from assc_verify.report.sections.trajectory import trajectory_section
from assc_verify.report.sections.user import user_claims_section

SECTIONS: dict[str, Callable[[ReportContext, Any], Section]] = {
    "model": model_section,
    "parameters": parameters_section,
    "trajectory": trajectory_section,
    "simulation": simulation_section,
    "stability": stability_section,
    "experiment": experiment_section,
    "embedded": embedded_section,
}
"""Report sections in the order they appear (their keys are :data:`~assc_verify.report.common.SECTION_KEYS`,
which the options check ``skip`` against without importing the sections; ``tests/test_report.py`` holds the
two equal)."""


def sections_for(opts: Any) -> dict[str, Callable[[ReportContext, Any], Section]]:
    """The sections a report runs, on the paper's robot or (``opts.robot``) another: :data:`SECTIONS`, and a last
    one of the user's own claims where parts are registered (:func:`assc_verify.claims.register_part`)."""
    from assc_verify.claims.registry import user_parts

    return {**SECTIONS, "user": user_claims_section} if user_parts() else SECTIONS
