"""The certificate of a user's Lyapunov candidate (:func:`assc_verify.stability.candidate.certify_decrease`) on
the worked example: PD plus gravity on the two-link arm regulating to (0.5, 0.3) rad, |dq_i| <= 2 rad/s.

    python benchmarks/bench_certify_candidate.py [--boxes 20000]

Prints, for each region (the energy over a fixed configuration, over a narrow and a wide box of angles, with
and without the ball ||dq|| < 0.1 rad/s taken out; the potential alone over the joint box), the verdict, the
bracket of sup dV/dt, the boxes used and the wall time, so that the budget a region needs is visible.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from assc_verify.control import load_controller
from assc_verify.plugins import resolve
from assc_verify.stability.candidate import Region, certify_decrease, load_candidate

ROOT = Path(__file__).resolve().parents[1]
LAWS = ROOT / "docs" / "examples" / "controllers"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--boxes", type=int, default=20_000, help="box budget per region")
    args = ap.parse_args()
    arm = resolve(str(ROOT / "urdf" / "two_link_planar.urdf"))
    law = load_controller(f"{LAWS / 'pd_gravity.py'}:pd_gravity", arm)
    cases = [
        ("energy", "phi = (0.5, 0.3), ||dq|| >= 0.1", (0.5, 0.3), (0.5, 0.3), 0.1),
        ("energy", "phi = (1.2, -0.7), ||dq|| >= 0.1", (1.2, -0.7), (1.2, -0.7), 0.1),
        ("energy", "phi = (0.5, 0.3), all dq (dq = 0 inside)", (0.5, 0.3), (0.5, 0.3), 0.0),
        ("energy", "phi1 = 0.5, phi2 in 0.3 +- 0.01, ||dq|| >= 0.5", (0.5, 0.29), (0.5, 0.31), 0.5),
        ("energy", "phi in (0.5, 0.3) +- 0.1, ||dq|| >= 0.5", (0.4, 0.2), (0.6, 0.4), 0.5),
        ("energy", "the joint box, ||dq|| >= 0.1", tuple(arm.lower), tuple(arm.upper), 0.1),
        ("potential_only", "the joint box", tuple(arm.lower), tuple(arm.upper), 0.0),
    ]
    print(f"{'candidate':<15} {'region':<48} {'verdict':<10} {'sup dV/dt bracket':<28} {'boxes':>6} {'s':>6}")
    for cand, label, lo, hi, rate_ball in cases:
        V = load_candidate(f"{LAWS / 'lyapunov.py'}:{cand}")
        region = Region(lo, hi, rate=2.0, t_max=0.0, outside_rate=rate_ball)
        t0 = time.perf_counter()
        res = certify_decrease(law, V, arm, region, setpoint=[0.5, 0.3], max_boxes=args.boxes)
        b = res.bound
        bracket = f"[{b.found:.5g}, {b.bound:.5g}]"
        print(f"{cand:<15} {label:<48} {res.verdict:<10} {bracket:<28} {b.boxes:>6} {time.perf_counter() - t0:>6.1f}")


if __name__ == "__main__":
    main()
