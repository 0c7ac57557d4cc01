"""Figures of the report.  The only package of the library that plots (beside the robustness sweep's own).

Each function takes result objects, draws one figure, saves it as PNG and returns the path.  The Agg backend
is used, so nothing needs a display.  One module per part of the report: :mod:`.model`, :mod:`.runs`,
:mod:`.stability`, :mod:`.experiment`; every figure is importable from here.
"""

from __future__ import annotations

from assc_verify.report.figures.experiment import (
    embedded_budget,
    experiment_duty,
    experiment_errors,
    experiment_map,
    experiment_warm_start,
)
from assc_verify.report.figures.model import crosscheck_errors, eigen_landscape, skew_path
from assc_verify.report.figures.runs import (
    approximation,
    control_torques,
    joint_references,
    run_figures,
    tracking_errors,
    weights,
    workspace_circle,
    workspace_tracking,
)
from assc_verify.report.figures.stability import (
    candidate_rate_plane,
    certified_paving,
    lyapunov_regions,
    sampled_radius,
    weights_horizon,
)

__all__ = [
    "approximation",
    "candidate_rate_plane",
    "certified_paving",
    "control_torques",
    "crosscheck_errors",
    "eigen_landscape",
    "embedded_budget",
    "experiment_duty",
    "experiment_errors",
    "experiment_map",
    "experiment_warm_start",
    "joint_references",
    "lyapunov_regions",
    "run_figures",
    "sampled_radius",
    "skew_path",
    "tracking_errors",
    "weights",
    "weights_horizon",
    "workspace_circle",
    "workspace_tracking",
]
