"""``assc-verify report``: the verification report of the paper (or, with ``--robot``, beyond it)."""

from __future__ import annotations

import argparse
from pathlib import Path

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.errors import OptionError


def run(args: argparse.Namespace) -> int:
    from assc_verify.claims.stored import default_store
    from assc_verify.report.common import ReportOptions
    from assc_verify.report.document import write_report

    say = None if args.quiet else fmt.progress
    if args.robot and args.findings:
        raise OptionError("findings", args.findings, "is the paper's report's; each robot's report has its own")
    if args.robot:  # the paper's checks that apply to another robot, one report per robot
        from assc_verify.cli.inputs import is_default
        from assc_verify.plugins import resolve_with_task

        out = Path(args.out or "report_beyond")
        resolved = [resolve_with_task(r) for r in args.robot]  # every robot is resolved before any report is written
        plans = [
            (
                ReportOptions(
                    samples=args.samples,
                    seed=args.seed,
                    workers=args.workers,
                    # the default robot (the paper's, however it is named) gets the paper's report
                    robot=None if is_default(robot) else r,
                    duration=args.duration,
                    skip=args.skip,
                    urdf=Path(args.urdf) if args.urdf else None,
                    robustness=Path(args.robustness) if args.robustness else None,
                    store=default_store(),
                    fresh=args.fresh,
                ),
                out / _stem(r),
            )
            for r, robot in zip(args.robot, resolved, strict=True)
        ]
        if len({folder for _, folder in plans}) < len(plans):
            raise OptionError("robot", ", ".join(args.robot), "names one robot twice")
        for robot_opts, folder in plans:
            fmt.report(write_report(folder, robot_opts, say))
        return EXIT_OK
    opts = ReportOptions(
        samples=args.samples,
        seed=args.seed,
        urdf=Path(args.urdf) if args.urdf else None,
        robustness=Path(args.robustness) if args.robustness else None,
        workers=args.workers,
        skip=args.skip,
        store=default_store(),
        fresh=args.fresh,
    )
    if args.findings:  # refused before the report runs: a folder there, or a place that cannot be written
        from assc_verify.files import check_new_file

        if Path(args.findings).suffix.lower() == ".json":
            raise OptionError("findings", args.findings, "names the data file written beside the prose; give FILE.md")
        for path in (Path(args.findings), Path(args.findings).with_suffix(".json")):
            check_new_file(path, "findings")
    summary = write_report(args.out or "report", opts, say)
    if args.findings:  # and its data beside it (FILE.json), which the copy renders from
        from assc_verify.files import write_user_text

        write_user_text(args.findings, summary.findings_md.read_text(encoding="utf-8"), "findings")
        data = summary.findings_md.with_suffix(".json").read_text(encoding="utf-8")
        write_user_text(Path(args.findings).with_suffix(".json"), data, "findings")
    fmt.report(summary)
    return EXIT_OK


def _stem(robot: str) -> str:
    """The folder of a robot's report: its name, or a URDF file's stem."""
    p = Path(robot)
    return p.stem if p.suffix.lower() == ".urdf" else robot.replace("/", "_")
