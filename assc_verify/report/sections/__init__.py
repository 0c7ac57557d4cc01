"""The report's sections, one module per part of the paper, in the order they appear (:data:`SECTIONS`).

Each section runs its computations, draws its figures and returns a :class:`~assc_verify.report.common.Section`:
its claims, its Markdown and its machine-readable results.
"""

from __future__ import annotations

from collections.abc import Callable

from assc_verify.report.common import ReportContext, Section
from assc_verify.report.sections.embedded import embedded_section
from assc_verify.report.sections.experiment import experiment_section
from assc_verify.report.sections.model import model_section
from assc_verify.report.sections.parameters import parameters_section
from assc_verify.report.sections.simulation import simulation_section
from assc_verify.report.sections.stability import stability_section
from assc_verify.report.sections.trajectory import trajectory_section

SECTIONS: dict[str, Callable[[ReportContext], Section]] = {
    "model": model_section,
    "parameters": parameters_section,
    "trajectory": trajectory_section,
    "simulation": simulation_section,
    "stability": stability_section,
    "experiment": experiment_section,
    "embedded": embedded_section,
}
"""Report sections in the order they appear."""
