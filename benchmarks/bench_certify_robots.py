"""Certified Property 1 on other robots: m_min, m_max, c_C and b_G of the UR5's and the Panda's rigid-body models over
their joint boxes (each range cut to one turn), through the same code as the paper's robot
(:func:`assc_verify.certify.property1.certify_property1`), with a box budget per constant.

    python benchmarks/bench_certify_robots.py [--robots ur5,panda] [--boxes 5000] [--plot gap.png] [--affine]
        [--g-boxes N]

Prints the machine's size and load, then, per robot and constant, [found, certified], the relative gap, the boxes,
c_C's two searches apart (over the joints and the sphere of rates, and over the joints alone: the unfolding),
whether it reached the 1 % gap and the time, and how the bracket closed (the certified bound after 1, 2, 4, ...
boxes, with the seconds); and the paper's robot for comparison.  A certified m_min below zero means that the
budget did not even prove M positive definite over the box.  ``--plot`` draws the relative gap against the boxes,
one panel per robot, one line per constant.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from assc_verify.certify.property1 import certify_gravity, certify_property1
from assc_verify.plugins import resolve_with_task
from assc_verify.robots.scorbot.robot import scorbot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="ur5,panda", help="example-robot-data names, comma-separated")
    ap.add_argument("--boxes", type=int, default=5000, help="box budget of each constant's search")
    ap.add_argument("--plot", default="", help="draw the gap against the boxes to this PNG file")
    ap.add_argument("--affine", action="store_true", help="intersect the affine form into every enclosure")
    ap.add_argument("--g-boxes", type=int, default=0, help="b_G's own budget (default --boxes)")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f} (1 min)")
    traces: dict[str, dict[str, list[tuple[int, float, float, float]]]] = {}
    robots = [("scorbot (the paper's)", scorbot())] + [(n, resolve_with_task(n)) for n in args.robots.split(",") if n]
    for name, robot in robots:
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        t0 = time.perf_counter()
        cert = certify_property1(robot, lo, hi, max_boxes=args.boxes, affine=args.affine)
        print(f"{name}: {robot.n} joints, {time.perf_counter() - t0:.1f} s; expressions enclosed: {cert.terms}")
        if args.g_boxes:
            g = certify_gravity(robot, lo, hi, max_boxes=args.g_boxes, affine=args.affine)
            print(
                f"  b_G at {args.g_boxes} boxes: [found {g.found:.4g}, certified {g.bound:.4g}] N m, "
                f"gap {g.gap:.1%}, {g.wall_time_s:.1f} s"
            )
        rows = ("m_min", "m_max", "c_C", "c_C_sphere", "c_C_unfolded", "b_G")
        for key, unit in zip(rows, ("kg m^2",) * 5 + ("N m",), strict=True):
            b = getattr(cert, key)
            if b is None:
                continue
            print(
                f"  {key:12} [found {b.found:.4g}, certified {b.bound:.4g}] {unit}: gap {b.gap:.1%}, {b.boxes} boxes, "
                f"{'converged' if b.converged else 'budget spent'}, {b.wall_time_s:.1f} s"
            )
            print("        certified after " + ", ".join(f"{k}: {c:.4g} ({t:.1f} s)" for k, t, _f, c in b.trace))
            traces.setdefault(name, {})[key] = list(b.trace)
    if args.plot:
        _plot(traces, args.plot)


def _plot(traces: dict[str, dict[str, list[tuple[int, float, float, float]]]], path: str) -> None:
    """The relative gap |bound - found| / max(|found|, |bound|) against the boxes, per robot and constant."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(traces), figsize=(4.2 * len(traces), 3.4), squeeze=False, sharey=True)
    for ax, (name, per) in zip(axes[0], traces.items(), strict=True):
        for key, rows in per.items():
            k = np.array([r[0] for r in rows])
            gap = np.array([abs(r[3] - r[2]) / max(abs(r[2]), abs(r[3]), 1e-300) for r in rows])
            ax.loglog(k, np.maximum(gap, 1e-4), marker=".", label=key)
        ax.axhline(0.05, color="k", lw=0.8, ls="--")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("boxes")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("relative gap (5 %: dashed)")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"drew {path}")


if __name__ == "__main__":
    main()
