"""The report's sections, one module per part of the paper, in the order they appear (:data:`SECTIONS`), and
the parts of them that apply to another robot (:data:`ROBOT_SECTIONS`, ``assc-verify report --robot``).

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
from assc_verify.report.sections.simulation import robot_simulation_section, simulation_section
from assc_verify.report.sections.stability import stability_section
from assc_verify.report.sections.trajectory import robot_trajectory_section, trajectory_section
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
"""Report sections in the order they appear."""

ROBOT_SECTIONS: dict[str, Callable[[ReportContext, Any], Section]] = {
    "trajectory": robot_trajectory_section,
    "model": model_section,
    "simulation": robot_simulation_section,
    "stability": stability_section,
}
"""The sections on another robot: its task, its model, the paper's scenario and the stability argument.  The
paper's parameter table (eq. (18)'s kappas), its closed-form IK, the experiment's rig and the generated C's cycle
budget are the paper's robot's, so those parts stay with it."""


def sections_for(opts: Any) -> dict[str, Callable[[ReportContext, Any], Section]]:
    """The sections a report with these options runs: the paper's, or with ``opts.robot`` another robot's; and a
    last one of the user's own claims where parts are registered (:func:`assc_verify.claims.register_part`)."""
    from assc_verify.claims.registry import user_parts

    chosen = SECTIONS if getattr(opts, "robot", None) is None else ROBOT_SECTIONS
    return {**chosen, "user": user_claims_section} if user_parts() else chosen
