"""The certified stability section on this machine: eps_m's branch and bound over slices of t on 1 and 2 worker
processes, then the skew-symmetry slack, the chain and the counterexample box
(:mod:`assc_verify.stability.certified`), as the report computes them.

    python benchmarks/bench_certify_stability.py [--boxes 2000] [--slices 2] [--budgets 1000,2000,4000]

Prints, per worker count, the wall time of the slices and the bracket; the time of the rest of the
certificate; and, for each total budget of ``--budgets`` (on 2 workers), the bracket and the certified eta1'
of the fuzzy gain, so that the gap's price in time is visible.  Target: the whole certified section under 2
minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.stability import ClosedLoop, find_counterexample, uub_constants
from assc_verify.stability.certified import certify_slice, certify_uub, combine


def slices(n: int, boxes: int, workers: int) -> tuple[list, float]:
    t0 = time.perf_counter()
    if workers == 1:
        parts = [certify_slice(k, n, boxes, robot=scorbot()) for k in range(n)]
    else:
        with ProcessPoolExecutor(workers) as pool:
            parts = list(pool.map(certify_slice, range(n), [n] * n, [boxes] * n))
    return parts, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--boxes", type=int, default=2000, help="boxes per slice (the report's default)")
    ap.add_argument("--slices", type=int, default=2, help="slices of t (the report's default)")
    ap.add_argument("--budgets", default="1000,2000,4000,8000", help="total budgets to compare on 2 workers")
    args = ap.parse_args()
    loop = ClosedLoop(robot=scorbot())
    c = uub_constants(loop)
    ce = find_counterexample(loop, c, beta=None, region="corrected", eta1=c.eta1, examples=40)
    for workers in (1, 2):
        parts, wall = slices(args.slices, args.boxes, workers)
        e = combine(parts)
        print(
            f"eps_m, {args.slices} slices x {args.boxes} boxes on {workers} worker(s): {wall:.1f} s wall, "
            f"[found {e.found:.5g}, certified {e.bound:.5g}] N m, gap {e.gap:.1%}"
        )
    t0 = time.perf_counter()
    cert = certify_uub(loop, c, eps=parts, counterexample=ce)
    rest = time.perf_counter() - t0
    print(
        f"skew slack ({cert.skew.boxes} boxes), the chain and the counterexample box: {rest:.1f} s; "
        f"eta1' {cert.eta1_fuzzy:.5g} (fuzzy), box {'none' if cert.box is None else f'{cert.box.radius:.2g}'}"
    )
    print(f"certified section on 2 workers: {wall + rest:.1f} s (target 120 s)")
    for total in (int(b) for b in args.budgets.split(",") if b):
        parts, wall = slices(args.slices, max(total // args.slices, 1), 2)
        e = combine(parts)
        cert = certify_uub(loop, c, eps=parts)
        print(
            f"  {total} boxes: {wall:.1f} s wall on 2 workers, eps_m [{e.found:.5g}, {e.bound:.5g}] gap {e.gap:.1%}, "
            f"eta1' fuzzy {cert.eta1_fuzzy:.5g} (searched {cert.eta1_found:.5g})"
        )


if __name__ == "__main__":
    main()
