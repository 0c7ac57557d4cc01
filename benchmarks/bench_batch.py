"""Time 100 seeded disturbance runs of the paper's scenario on the fast engine, both cores.

    python benchmarks/bench_batch.py [--controller assc] [--runs 100] [--workers 2]

Target: at most 30 s for 100 runs on 2 cores.
"""

from __future__ import annotations

import argparse
import statistics

from _targets import target_line

from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.simulation.run import batch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="assc")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    rows, wall = batch(args.controller, Scenario(), seeds=range(args.runs), workers=args.workers, robot=scorbot())
    rms = [r["rms_error"] for r in rows]
    after = [r["max_error_after_convergence"] for r in rows]
    print(
        f"{args.runs} runs of {args.controller} (50 s each) with {args.workers} workers: {wall:.1f} s "
        f"({wall / args.runs:.2f} s per run)"
    )
    print(
        f"RMS |e|: mean {statistics.mean(rms):.4g}, sd {statistics.stdev(rms):.2g} rad; "
        f"max |e| after convergence: mean {statistics.mean(after):.3g}, max {max(after):.3g} rad; "
        f"diverged: {sum(r['diverged'] for r in rows)}"
    )
    print(target_line(f"{args.runs} seeded 50 s runs", wall, 30.0 * args.runs / 100, "s"))


if __name__ == "__main__":
    main()
