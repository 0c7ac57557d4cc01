"""Time both simulation engines and their compile step.

    python benchmarks/bench_engines.py [--controller assc] [--reference-duration 2]

Prints, for the paper's 50 s scenario on the fast engine: compile time on first
use (and whether it came from the disk cache), run time, real-time factor; and
the reference engine's real-time factor over a shorter run.  Target: the 50 s
ASSC scenario in at most 0.25 s of run time.
"""

from __future__ import annotations

import argparse
import statistics
import time

from _targets import target_line

from assc_verify.compiled import cache_dir
from assc_verify.control import make_controller
from assc_verify.simulation import Scenario
from assc_verify.simulation.fast import fast_engine, run_fast
from assc_verify.simulation.reference import run_reference


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="assc")
    ap.add_argument("--reference-duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    c = make_controller(args.controller)
    sc = Scenario()
    t = time.perf_counter()
    eng = fast_engine(c, sc.steps_per_log)
    build = time.perf_counter() - t
    print(f"compiled-code cache: {cache_dir()}")
    cc = eng.block.compile_time_s + eng.single.compile_time_s
    print(
        f"fast engine build: {build:.2f} s (of which C compilation {cc:.2f} s, library from cache: {eng.block.cached})"
    )
    walls = []
    for _ in range(args.repeat):
        r = run_fast(c, sc)
        walls.append(r.wall_time_s)
    w = statistics.median(walls)
    print(
        f"fast engine, {sc.duration:g} s at step {sc.step:g} s: median {w:.3f} s over {args.repeat} runs,"
        f" real-time factor {sc.duration / w:.1f}"
    )
    t = time.perf_counter()
    run_reference(c, Scenario(duration=args.reference_duration))
    wr = time.perf_counter() - t
    rtf = args.reference_duration / wr
    print(f"reference engine, {args.reference_duration:g} s: {wr:.2f} s, real-time factor {rtf:.3f}")
    print(f"  (50 s would take about {50 / rtf:.0f} s)")
    print(target_line(f"fast engine, {sc.duration:g} s {args.controller} run", w, 0.25, "s"))


if __name__ == "__main__":
    main()
