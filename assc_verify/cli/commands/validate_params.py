"""``assc-verify validate-params``: the paper's kappas as a rigid body (fit, identifiability, consistency)."""

from __future__ import annotations

import argparse

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK


def run(args: argparse.Namespace) -> int:
    from assc_verify.robots.scorbot.validate import validate_params

    d = validate_params(samples=args.samples, seed=args.seed, workers=args.workers)
    if args.json:
        fmt.print_json(d)
    else:
        fmt.validate_params(d)
    return EXIT_OK
