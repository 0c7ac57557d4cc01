"""``assc-verify report``: the verification report of the paper (or, with ``--robot``, beyond it)."""

from __future__ import annotations

import argparse
from pathlib import Path

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.errors import OptionError


def run(args: argparse.Namespace) -> int:
    from assc_verify.report.common import ReportOptions
    from assc_verify.report.document import write_report

    say = None if args.quiet else fmt.progress
    if args.robot:
        from assc_verify.report.beyond import write_robot_report

        if args.urdf is not None or args.robustness is not None:
            raise OptionError("robot", args.robot[0], "cannot be combined with --urdf or --robustness")
        res = write_robot_report(
            args.robot, args.out or "report_beyond", duration=args.duration, seed=args.seed, progress=say
        )
        fmt.robot_report(res)
        return EXIT_OK
    opts = ReportOptions(
        samples=args.samples,
        seed=args.seed,
        urdf=Path(args.urdf) if args.urdf else None,
        robustness=Path(args.robustness) if args.robustness else None,
        workers=args.workers,
    )
    fmt.report(write_report(args.out or "report", opts, say))
    return EXIT_OK
