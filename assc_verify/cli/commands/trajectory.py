"""``assc-verify trajectory``: the joint references of a robot's task by the CasADi IK (the paper's circle, eq. (19),
on the paper's robot)."""

from __future__ import annotations

import argparse
import io
from pathlib import Path

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.errors import OptionError


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from assc_verify.cli.inputs import robot_of
    from assc_verify.files import check_output_path, write_user_text
    from assc_verify.trajectory import sample_trajectory

    if args.out is not None:
        if Path(args.out).is_dir():
            raise OptionError("--out", args.out, "is a directory; give a file name")
        check_output_path(args.out, "--out")  # before the IK runs
    robot = robot_of(args)
    traj = sample_trajectory(duration=args.duration, rate=args.rate, elbow=args.elbow, robot=robot)
    if args.out is not None:
        header, data = traj.csv_rows()
        text = io.StringIO()
        np.savetxt(text, data, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
        write_user_text(args.out, text.getvalue(), "--out")
    s = traj.summary()
    if args.json:
        s["csv"] = args.out
        fmt.print_json(s)
    else:
        fmt.trajectory(s, args.out)
    return EXIT_OK
