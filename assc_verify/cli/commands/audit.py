"""``assc-verify audit``: the inertia audit of any URDF or example-robot-data robot."""

from __future__ import annotations

import argparse
from pathlib import Path

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK


def run(args: argparse.Namespace) -> int:
    from assc_verify.model.audit import audit_urdf, robot_urdf

    path = Path(args.urdf) if args.urdf else robot_urdf(args.robot)
    res = audit_urdf(path, robot=args.robot)
    if args.json:
        fmt.print_json(res.to_dict())
    else:
        fmt.audit(res)
    return EXIT_OK
