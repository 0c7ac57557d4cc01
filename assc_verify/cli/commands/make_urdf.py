"""``assc-verify make-urdf``: the Scorbot-ER's URDF regenerated from the paper's parameters (or checked)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from assc_verify.cli.exits import EXIT_FINDING, EXIT_OK


def run(args: argparse.Namespace) -> int:
    from assc_verify.files import read_user_text, write_user_text
    from assc_verify.robots.scorbot.urdf import default_urdf_path, scorbot_urdf_xml

    xml = scorbot_urdf_xml()
    if args.check:
        target = Path(args.out) if args.out else default_urdf_path()
        if read_user_text(target, "--out") != xml:
            print(
                f"{target} differs from what the generator writes; regenerate with assc-verify make-urdf --out {target}"
            )
            return EXIT_FINDING
        print(f"{target} is up to date")
        return EXIT_OK
    if args.out is None:
        sys.stdout.write(xml)
        return EXIT_OK
    write_user_text(args.out, xml, "--out")
    print(f"wrote {args.out}")
    return EXIT_OK
