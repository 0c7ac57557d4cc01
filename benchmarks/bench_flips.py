"""Time the flip-point search of every fragile claim (and of the experiment's period and error bounds, searched
whether or not they are fragile): evaluations of its evidence and wall time per claim.

    python benchmarks/bench_flips.py --sweep robustness [--claims PATTERN] [--dask]

Reads the sweep's robustness.json for which claims are fragile (``assc-verify robustness --out robustness``),
then runs :func:`assc_verify.robustness.flips.flip_points` for each with the sweep's settings, its searches (one
per assumption) on ``--workers`` processes: the library's process pool, or with ``--dask`` a local Dask cluster
of as many single-threaded workers.
Target: every fragile claim explained in under 5 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import time
from pathlib import Path

from _targets import target_line

from assc_verify.claims.registry import parts
from assc_verify.robustness.flips import ALWAYS, flip_points
from assc_verify.robustness.tasks import warm_up


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default="robustness", help="folder of a sweep (its robustness.json)")
    ap.add_argument("--claims", default="*")
    ap.add_argument("--workers", type=int, default=2, help="processes the searches are spread over (default 2)")
    ap.add_argument("--dask", action="store_true", help="on a local Dask cluster instead of the process pool")
    args = ap.parse_args()
    d = json.loads((Path(args.sweep) / "robustness.json").read_text())
    fragile = [
        c for c in d["claims"] if (not c["robust"] or c["id"] in ALWAYS) and fnmatch.fnmatchcase(c["id"], args.claims)
    ]
    warm_up([c["group"] for c in fragile])
    total = 0.0
    for c in fragile:
        part = parts()[c["group"]]
        settings = d.get("groups", {}).get(c["group"], {}).get("settings", dict(part.settings))
        settings = {k: tuple(v) if isinstance(v, list) else v for k, v in settings.items()}
        t0 = time.perf_counter()
        found, n = flip_points(
            part, c["id"], seed=d["design"]["seed"], settings=settings, workers=args.workers, dask=args.dask
        )
        wall = time.perf_counter() - t0
        total += wall
        flips = "; ".join(f.text() for f in found) or "none"
        print(f"{c['id']:28} {n:3d} evaluations, {wall:6.1f} s: {flips}")
    print(
        target_line(
            f"flip points of {len(fragile)} claims (the fragile ones and {', '.join(ALWAYS)}) on "
            f"{args.workers} {'Dask workers' if args.dask else 'processes'}",
            total,
            300.0,
            "s",
        )
    )


if __name__ == "__main__":
    main()
