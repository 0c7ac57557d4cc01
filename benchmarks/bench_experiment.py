"""Time the emulated experiment of Sec. 3.2 and its (period, K) map.

    python benchmarks/bench_experiment.py [--repeat 3] [--map] [--robot NAME] [--part [--duration S]]

Prints the build time of the compiled loop (and whether it came from the disk cache), the run
time of a 50 s emulated experiment at the paper's 0.01 s period against the 2 s target, the time
of one linearised stability judgement, and with ``--map`` the time of the report's (period, K)
map (7 periods x 6 gains, a linearisation and a 20 s emulation per cell).  ``--robot`` runs it on another robot
(a plug-in's or example-robot-data name, or a URDF; default the paper's); ``--part`` also times the report's
experiment part as ``report --robot`` measures it (the claims' runs and the report's extras, over ``--duration``
s).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from assc_verify.compiled import cache_dir
from assc_verify.control import make_controller
from assc_verify.experiment.analysis import largest_stable_period, spectral_radius, stability_map
from assc_verify.experiment.emulate import run_experiment
from assc_verify.experiment.loop import experiment_engine
from assc_verify.plugins import resolve

TARGET_S = 2.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="assc")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--map", action="store_true", help="also time the (period, K) map")
    ap.add_argument("--robot", default="scorbot", help="the robot (default the paper's)")
    ap.add_argument("--part", action="store_true", help="also time the report's experiment part on the robot")
    ap.add_argument("--duration", type=float, default=None, help="with --part: emulated time [s] (default 50)")
    args = ap.parse_args()
    robot = resolve(args.robot)
    print(f"machine: {os.cpu_count()} cores; compiled-code cache: {cache_dir()}")
    c = make_controller(args.controller)
    t = time.perf_counter()
    eng = experiment_engine(c, 50, robot=robot)
    print(f"loop build: {time.perf_counter() - t:.2f} s (C compilation {eng.compile_time_s:.2f} s, "
          f"from cache: {eng.block.cached})")  # fmt: skip
    run_experiment(c, robot=robot)  # warm start simulation and first call
    walls = []
    for _ in range(args.repeat):
        ex = run_experiment(c, robot=robot)
        walls.append(ex.run.wall_time_s)
    w = statistics.median(walls)
    print(f"50 s emulated experiment, 0.01 s period, 50 RK4 steps per period: loop {w:.3f} s "
          f"(median of {args.repeat}; whole call {ex.wall_time_s:.3f} s); target {TARGET_S:g} s, "
          f"ratio {w / TARGET_S:.2f}")  # fmt: skip
    t = time.perf_counter()
    spectral_radius(c, robot=robot)
    first = time.perf_counter() - t
    t = time.perf_counter()
    rho = spectral_radius(c, robot=robot)
    print(f"spectral radius at 0.01 s: {rho:.3f} in {time.perf_counter() - t:.3f} s (first call {first:.2f} s)")
    t = time.perf_counter()
    Ts = largest_stable_period(c, robot=robot)
    print(f"largest stable period {Ts * 1e3:.3g} ms, found in {time.perf_counter() - t:.2f} s")
    if args.map:
        t = time.perf_counter()
        stability_map(c, [1e-3, 2e-3, 3e-3, 5e-3, 7e-3, 1e-2, 1.5e-2], [2.0, 3.0, 5.0, 8.0, 12.0, 25.0], robot=robot)
        print(f"(period, K) map, 7 x 6 cells: {time.perf_counter() - t:.1f} s")
    if args.part:
        from assc_verify.claims import experiment

        t = time.perf_counter()
        other = None if args.robot == "scorbot" else robot
        experiment.measure(None, other, extras=True, duration=args.duration)
        print(f"the report's experiment part on {robot.name}: {time.perf_counter() - t:.1f} s")


if __name__ == "__main__":
    main()
