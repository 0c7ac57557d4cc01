"""``assc-verify robots``: the robot plug-ins installed in this environment (``assc_verify.robots`` entry points),
each with its distribution, its joints and its model's digest, or why it does not build; and the other names
``--robot`` takes."""

from __future__ import annotations

import argparse

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_BAD_INPUT, EXIT_OK


def run(args: argparse.Namespace) -> int:
    from assc_verify.plugins import DEFAULT_ROBOT, describe

    rows = describe()
    if args.json:
        fmt.print_json({"default": DEFAULT_ROBOT, "plugins": rows})
    else:
        fmt.robots(rows, DEFAULT_ROBOT)
    return EXIT_BAD_INPUT if any("error" in r for r in rows) else EXIT_OK
