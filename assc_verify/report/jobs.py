"""The report's jobs: one per section and the sampled-data bisections, ordered longest first; what a worker
runs for one job.  The sections (:func:`~assc_verify.report.sections.sections_for`) are read when the jobs are
planned and run (so that a caller may run a subset)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from assc_verify.report import sections
from assc_verify.report.common import Progress, ReportContext, ReportOptions, other_robot
from assc_verify.report.parallel import Job
from assc_verify.robot import Robot

JOB_COSTS = {
    "simulation": 30.0,
    "sampled.asc": 21.0,
    "sampled.assc": 20.0,
    "stability": 17.0,
    "experiment": 16.0,
    "embedded": 13.0,
    "parameters": 6.0,
    "model": 8.0,
    "trajectory": 1.0,
}
"""Rough wall time of each job on a 2-core machine with a warm cache [s], as measured when the jobs were
split (later speed-ups shortened some; ``benchmarks/bench_report.py`` prints the current ones); they only
order the queue, longest first."""


def report_jobs(opts: ReportOptions) -> list[Job]:
    """The report's jobs: one per section of :data:`~assc_verify.report.sections.SECTIONS`, and the sampled-data
    bisections of ASSC and ASC when the stability section computes them (it then reads them)."""
    from assc_verify.stability import SAMPLED_CONTROLLERS

    chosen = sections.sections_for(opts)
    sampled = opts.sampled_study and opts.robot is None and "stability" in chosen
    extra = [f"sampled.{c}" for c in SAMPLED_CONTROLLERS] if sampled else []
    jobs = [
        Job(
            key,
            f"[{i}/{len(chosen)}] section '{key}'",
            JOB_COSTS.get(key, 1.0),
            tuple(extra) if key == "stability" else (),
        )
        for i, key in enumerate(chosen, start=1)
    ]
    jobs += [Job(k, f"job '{k}': bisection of the sampled-data limit", JOB_COSTS.get(k, 1.0)) for k in extra]
    return jobs


def report_job(
    job: Job,
    out_dir: Path,
    opts: ReportOptions,
    robot: Robot | None,
    workers: int,
    shared: dict[str, Any],
    progress: Progress,
) -> Any:
    """One job's value (run in a worker process, or in the report's own when ``workers`` is 1).

    ``robot`` is the report's robot; None when it is another robot (``opts.robot``) and the jobs run in worker
    processes, which then load it themselves, because a URDF robot's model holds CasADi expressions, which do
    not travel between processes.
    """
    if job.key.startswith("sampled."):
        from assc_verify.stability import SAMPLED_HORIZON
        from assc_verify.stability.sampled import sampled_limit

        return sampled_limit(job.key.split(".", 1)[1], horizon=SAMPLED_HORIZON)
    if robot is None:
        robot = other_robot(opts.robot or "")
    ctx = ReportContext(out_dir, opts, progress, robot, shared, inner_workers=1 if workers > 1 else None)
    return sections.sections_for(opts)[job.key](ctx)
