"""Time the reference trajectory: eq. (19) for 50 s at 1 kHz (50,001 samples of phi, dphi, ddphi).

    python benchmarks/bench_trajectory.py [--rate 1000] [--duration 50] [--repeat 5]

The first run of a process includes building the CasADi functions and loading
(or, on a fresh machine, compiling) the fused IK pass; later runs reuse them.
Both are printed.  Target: under 1 s on 2 cores.
"""

from __future__ import annotations

import argparse
import statistics
import time

from _targets import target_line

from assc_verify.compiled import cache_dir
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.trajectory import sample_trajectory


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--duration", type=float, default=50.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    robot = scorbot()
    t = time.perf_counter()
    tr = sample_trajectory(duration=args.duration, rate=args.rate, robot=robot)
    first = time.perf_counter() - t
    times = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        tr = sample_trajectory(duration=args.duration, rate=args.rate, robot=robot)
        times.append(time.perf_counter() - t)
    s = tr.summary()
    print(f"samples: {s['n_samples']} ({args.duration:g} s at {args.rate:g} Hz), compiled-code cache: {cache_dir()}")
    print(f"first call in this process: {first:.3f} s (CasADi graphs, compiled IK pass)")
    print(f"later calls: median {statistics.median(times):.3f} s, min {min(times):.3f} s, max {max(times):.3f} s")
    print(f"max |FK(q) - p| = {s['max_fk_residual']:.2e} m, min sigma(J) = {s['min_singular_value']:.4g} m/rad")
    print(
        target_line(
            f"trajectory, {s['n_samples']} samples", statistics.median(times), 1.0 * s["n_samples"] / 50_001, "s"
        )
    )


if __name__ == "__main__":
    main()
