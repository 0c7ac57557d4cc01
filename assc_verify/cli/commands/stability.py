"""``assc-verify stability``: the UUB constants, the counterexample searches, the derivation steps and the
sampled-data limit (the paper's), or with ``--robot`` the n-joint argument on another robot."""

from __future__ import annotations

import argparse
from typing import Any

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.cli.inputs import inconsistent_links


def run(args: argparse.Namespace) -> int:
    from assc_verify.stability import Domain, analyse

    dom = Domain(e_max=args.e_max, de_max=args.de_max)
    if args.robot is not None:
        if args.certify:
            from assc_verify.errors import OptionError

            raise OptionError("--certify", args.robot, "certifies the paper's robot only (leave out --robot)")
        return _robot(args, dom)
    res = analyse(
        examples=args.examples, seed=args.seed, sampled=not args.skip_sampled, domain=dom, progress=fmt.progress,
        certify=args.certify, certify_boxes=args.boxes,
    )  # fmt: skip
    d = res.to_dict()
    if args.json:
        fmt.print_json(d)
    else:
        fmt.stability(d)
    return EXIT_OK


def _robot(args: argparse.Namespace, dom: Any) -> int:
    from assc_verify.kinematics.references import default_path, fourier_reference
    from assc_verify.robots.scorbot.robot import named_robot
    from assc_verify.stability.robot import robot_stability

    robot = named_robot(args.robot)
    reference = fourier_reference(robot, default_path(robot))  # a path it cannot follow is refused first
    inconsistent_links(robot.source, robot)
    if not args.json:
        fmt.note(f"{robot.describe()}: compiling the n-joint Lyapunov derivative ...")
    res = robot_stability(robot, reference, domain=dom, samples=args.samples, seed=args.seed)
    d = res.to_dict()
    if args.json:
        fmt.print_json(d)
    else:
        fmt.robot_stability(d, robot)
    return EXIT_OK
