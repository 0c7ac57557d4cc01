"""What a report's job renders once the claims layer measured it (:func:`assc_verify.claims.plan.run_job`
calls :func:`finish` in the job's worker)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from assc_verify.report import sections
from assc_verify.report.common import Progress, ReportContext, ReportOptions
from assc_verify.robot import Robot


def finish(
    key: str,
    measured: Any,
    out_dir: Path,
    opts: ReportOptions,
    robot: Robot,
    shared: dict[str, Any],
    progress: Progress,
    inner_workers: int | None,
) -> Any:
    """The section of a measured part: its figures, Markdown, results and claims rows."""
    ctx = ReportContext(out_dir, opts, progress, robot, shared, inner_workers=inner_workers)
    return sections.sections_for(opts)[key](ctx, measured)
