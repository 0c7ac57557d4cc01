"""``assc-verify robustness``: the claims re-judged over the assumed values' plausible ranges."""

from __future__ import annotations

import argparse
from typing import Any

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.errors import OptionError


def parse_range(text: str) -> tuple[str, tuple[Any, ...]]:
    """``--range NAME=LOW:HIGH[:SCALE]`` as (NAME, (LOW, HIGH[, SCALE]))."""
    name, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or len(parts) not in (2, 3):
        raise OptionError("range", text, "give NAME=LOW:HIGH or NAME=LOW:HIGH:SCALE")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise OptionError("range", text, "LOW and HIGH must be numbers") from None
    return name.strip(), (low, high, *parts[2:])


def run(args: argparse.Namespace) -> int:
    from assc_verify.claims.assumptions import assumptions
    from assc_verify.robustness.sweep import sweep

    if args.list:
        table = assumptions(printing_precision=args.printing_precision, include_numerical=True)
        if args.json:
            fmt.print_json([{**a.to_dict(), "swept": a.swept} for a in table])
        else:
            fmt.assumptions(table)
        return EXIT_OK
    res = sweep(
        args.claims,
        samples=args.samples,
        seed=args.seed,
        method=args.method,
        workers=args.workers,
        scheduler=args.scheduler,
        serial=args.serial,
        out=args.out,
        printing_precision=args.printing_precision,
        ranges=dict(parse_range(t) for t in args.range),
        progress=not args.quiet,
        flips=args.flips,
    )
    if args.json:
        fmt.print_json(res.to_dict())
    else:
        fmt.robustness(res, args.out)
    return EXIT_OK
