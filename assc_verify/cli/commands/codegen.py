"""``assc-verify codegen``: one control step as C, checked on the host and on an emulated Cortex-M4F."""

from __future__ import annotations

import argparse

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_FINDING, EXIT_OK


def run(args: argparse.Namespace) -> int:
    from assc_verify.cli.inputs import robot_of
    from assc_verify.control import make_controller
    from assc_verify.embedded.check import check_codegen
    from assc_verify.files import prepare_out_dir

    robot = robot_of(args)
    ctrl = make_controller(args.controller)
    prepare_out_dir(args.out, option="out")  # a folder that cannot be written is refused before any work
    if not args.json:
        fmt.note(f"generating {args.precision}-precision C for {ctrl.name} and checking it ...")
    res = check_codegen(ctrl, args.precision, args.out, robot=robot, target=not args.no_target)
    d = res.to_dict()
    if args.json:
        fmt.print_json(d)
    else:
        fmt.codegen(d, ctrl.name, args.precision)
    return EXIT_OK if res.matches else EXIT_FINDING
