"""``assc-verify claims``: every claim the library judges (the paper's and your own ``--part``), with its part,
where in the paper it is, the assumptions (and stated values with a what-if range) it reads and whether the sweep
re-judges it."""

from __future__ import annotations

import argparse
import fnmatch

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.errors import OptionError


def run(args: argparse.Namespace) -> int:
    from assc_verify.claims.assumptions import stated_values
    from assc_verify.claims.registry import parts

    stated = {a.name for a in stated_values()}
    pats = [p.strip() for p in str(args.claims).split(",") if p.strip()]
    if not pats:
        raise OptionError("claims", args.claims, "no pattern given ('*', the default, lists every claim)")
    rows = [
        {
            "id": c.id,
            "part": p.name,
            "quote": c.quote,
            "where": c.where,
            "reads": list(c.reads) + (["model.kappa* (with --printing-precision)"] if p.kappas else []),
            "stated": [r for r in c.reads if r in stated],  # the paper's values a flip search may move
            "swept": c.id in p.swept_ids,
        }
        for p in parts().values()
        for c in p.claims
        if any(fnmatch.fnmatchcase(c.id, pat) for pat in pats)
    ]
    if not rows:
        raise OptionError("claims", args.claims, "matches no claim (assc-verify claims lists them all)")
    if args.json:
        fmt.print_json(rows)
    else:
        fmt.claims(rows)
    return EXIT_OK
