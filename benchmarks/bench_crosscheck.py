"""Time the model cross-check.

    python benchmarks/bench_crosscheck.py [--samples 10000] [--repeat 5]

Prints the wall time of :func:`assc_verify.model.crosscheck.crosscheck` (all
terms, skew-symmetry, Christoffel, gravity and Property 1) and of its parts.
Target: under 2 s for 10,000 samples on 2 cores.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from _targets import target_line

from assc_verify.model.crosscheck import crosscheck
from assc_verify.robots.scorbot.bounds import property1_bounds
from assc_verify.robots.scorbot.eq18_check import Eq18Model
from assc_verify.robots.scorbot.urdf import load_scorbot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    t = time.perf_counter()
    model = load_scorbot()
    load_s = time.perf_counter() - t
    crosscheck(model, Eq18Model(), samples=100)  # warm-up (CasADi graphs, imports)

    times = []
    for i in range(args.repeat):
        t = time.perf_counter()
        res = crosscheck(model, Eq18Model(), samples=args.samples, seed=i)
        times.append(time.perf_counter() - t)
    p1 = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        property1_bounds(upper=model.upper, lower=model.lower, velocity=model.velocity_limit)
        p1.append(time.perf_counter() - t)
    q = np.random.default_rng(0).uniform(model.lower, model.upper, (args.samples, 3))
    t = time.perf_counter()
    model.mass_matrix_jacobian(q)
    djac = time.perf_counter() - t

    print(f"URDF load (Pinocchio)                 {load_s * 1e3:8.1f} ms")
    print(
        f"crosscheck, {args.samples} samples: median {statistics.median(times):.3f} s, "
        f"min {min(times):.3f} s, max {max(times):.3f} s over {args.repeat} runs (agree={res.agree})"
    )
    print(f"  of which Property 1 (grid + IPOPT)  median {statistics.median(p1):.3f} s")
    print(f"  of which exact dM/dq, Pinocchio     {djac:.3f} s ({djac / args.samples * 1e6:.1f} us/sample)")
    print(f"  per sample, whole check             {statistics.median(times) / args.samples * 1e6:.1f} us")
    print(
        target_line(f"crosscheck, {args.samples} samples", statistics.median(times), 2.0 * args.samples / 10_000, "s")
    )


if __name__ == "__main__":
    main()
