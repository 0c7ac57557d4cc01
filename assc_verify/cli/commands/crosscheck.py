"""``assc-verify crosscheck``: a closed form (eq. (18), or the user's) against a URDF; MuJoCo as a third engine."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_FINDING, EXIT_OK
from assc_verify.errors import OptionError


def run(args: argparse.Namespace) -> int:
    from assc_verify.model.crosscheck import crosscheck
    from assc_verify.model.pinocchio_model import RigidBodyModel

    closed_form: Any
    if args.engine == "mujoco":
        return _mujoco(args)
    if args.robot is not None:
        raise OptionError("robot", args.robot, "is for --engine mujoco; give the Scorbot's URDF with --urdf")
    if args.model is not None:
        from assc_verify.dynamics.user import load_user_model

        if args.urdf is None:
            raise OptionError("model", args.model, "needs --urdf, the robot the closed form describes")
        model = RigidBodyModel.from_urdf(args.urdf)
        closed_form = load_user_model(args.model, model.nv)
    else:
        from assc_verify.robots.scorbot.eq18_check import paper_crosscheck_inputs

        model, closed_form = paper_crosscheck_inputs(args.urdf)
    for note in model.notes:
        print(f"assc-verify crosscheck: warning: {note}", file=sys.stderr)
    res = crosscheck(model, closed_form, samples=args.samples, seed=args.seed)
    if args.json:
        fmt.print_json(res.to_dict())
    else:
        fmt.crosscheck(res, "model" if args.model is not None else "paper")
    return EXIT_OK if res.agree else EXIT_FINDING


def _mujoco(args: argparse.Namespace) -> int:
    from assc_verify.model.mujoco_check import mujoco_crosscheck
    from assc_verify.robot import load_robot
    from assc_verify.robots.scorbot.robot import scorbot
    from assc_verify.robots.scorbot.urdf import default_urdf_path

    if args.model is not None:
        raise OptionError("model", args.model, "is for --engine pinocchio")
    if args.robot is not None and args.urdf is not None:
        raise OptionError("robot", args.robot, "give --robot or --urdf, not both")
    if args.robot is not None:
        robot = load_robot(args.robot)
    elif args.urdf is not None and Path(args.urdf).resolve() != default_urdf_path().resolve():
        robot = load_robot(args.urdf)
    else:
        robot = scorbot(args.urdf)
    res = mujoco_crosscheck(robot, samples=args.samples, seed=args.seed)
    if args.json:
        fmt.print_json(res.to_dict())
    else:
        fmt.mujoco(res, robot)
    return EXIT_OK if res.agree else EXIT_FINDING
