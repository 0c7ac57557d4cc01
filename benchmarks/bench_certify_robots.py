"""Certified Property 1 on other robots: m_min, m_max, c_C and b_G of the UR5's and the Panda's rigid-body models over
their joint boxes (each range cut to one turn), through the same code as the paper's robot
(:func:`assc_verify.certify.property1.certify_property1`), with a box budget per constant.

    python benchmarks/bench_certify_robots.py [--robots ur5,panda] [--boxes 5000]

Prints, per robot and constant, [found, certified], the relative gap, the boxes, whether it reached the 1 % gap
and the time; and the paper's robot for comparison.  A certified m_min below zero means that the budget did not
even prove M positive definite over the box.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from assc_verify.certify.property1 import certify_property1
from assc_verify.plugins import resolve_with_task
from assc_verify.robots.scorbot.robot import scorbot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="ur5,panda", help="example-robot-data names, comma-separated")
    ap.add_argument("--boxes", type=int, default=5000, help="box budget of each constant's search")
    args = ap.parse_args()
    robots = [("scorbot (the paper's)", scorbot())] + [(n, resolve_with_task(n)) for n in args.robots.split(",") if n]
    for name, robot in robots:
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        t0 = time.perf_counter()
        cert = certify_property1(robot, lo, hi, max_boxes=args.boxes)
        print(f"{name}: {robot.n} joints, {time.perf_counter() - t0:.1f} s")
        for key, unit in (("m_min", "kg m^2"), ("m_max", "kg m^2"), ("c_C", "kg m^2"), ("b_G", "N m")):
            b = getattr(cert, key)
            print(
                f"  {key:5} [found {b.found:.4g}, certified {b.bound:.4g}] {unit}: gap {b.gap:.1%}, {b.boxes} boxes, "
                f"{'converged' if b.converged else 'budget spent'}, {b.wall_time_s:.1f} s"
            )


if __name__ == "__main__":
    main()
