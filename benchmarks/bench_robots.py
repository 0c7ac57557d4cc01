"""Other robots: the compiled engine on the UR5 and a user model's cross-check against the UR5 URDF.

Prints, against the targets:

* build and run time of a 10 s ASSC loop on the UR5 (6 joints) in the compiled
  engine; target: the run under 3 s once compiled (the compiled library is
  cached on disk, so only the first build on a machine pays the compiler);
* the cross-check of a user's closed form (``benchmarks/models/ur5_closed_form.py``,
  the library's CasADi recursion behind the NumPy interface) against the
  UR5's URDF in Pinocchio with 10,000 samples.

Run:  python benchmarks/bench_robots.py [--samples N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from assc_verify.control.laws import make_controller
from assc_verify.dynamics.user import load_user_model
from assc_verify.kinematics.references import fourier_reference, workspace_circle
from assc_verify.model.crosscheck import crosscheck
from assc_verify.robot import load_robot
from assc_verify.simulation.compiled_engine import compiled_engine, run_compiled
from assc_verify.simulation.scenario import Scenario

RUN_TARGET_S = 3.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000, help="cross-check samples (default 10000)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    ur5 = load_robot("ur5")
    t_load = time.perf_counter() - t0
    t0 = time.perf_counter()
    fourier_reference(ur5, workspace_circle(ur5))
    t_ref = time.perf_counter() - t0
    sc = Scenario(duration=10.0, load_time=5.0)
    ctrl = make_controller("assc")
    t0 = time.perf_counter()
    eng = compiled_engine(ctrl, ur5.dynamics, sc.steps_per_log)
    t_build = time.perf_counter() - t0
    cached = eng.block.cached
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        res = run_compiled(ctrl, sc, ur5)
        runs.append(time.perf_counter() - t0)
    best = min(runs)
    print(f"UR5 loaded in {t_load:.2f} s; IK of the circle (256 points) and its Fourier series in {t_ref:.2f} s")
    print(
        f"compiled engine, ASSC, 6 joints, 10 s at step {sc.step:g} s: build {t_build:.1f} s "
        f"({'compiled library from the cache' if cached else 'code generation and C compilation'}); "
        f"run {best:.2f} s (best of 3, reference included; integration alone {res.wall_time_s:.2f} s), "
        f"target < {RUN_TARGET_S:g} s: {'met' if best < RUN_TARGET_S else 'MISSED'} "
        f"({best / RUN_TARGET_S:.2f} of the target)"
    )
    spec = f"{Path(__file__).parent / 'models' / 'ur5_closed_form.py'}:ur5"
    t0 = time.perf_counter()
    user = load_user_model(spec, ur5.n)
    model_fn, calls = user.function, [0]

    def counted(q, dq):  # count the model's evaluations: they, not the checks, dominate for this model
        calls[0] += 1
        return model_fn(q, dq)

    user.function = counted
    cc = crosscheck(ur5.rigid_body, user, samples=args.samples)
    t_cc = time.perf_counter() - t0
    q = ur5.home
    t0 = time.perf_counter()
    for _ in range(2000):
        model_fn(q, q)
    per_call = (time.perf_counter() - t0) / 2000
    print(
        f"cross-check of a user model against the UR5 URDF, {args.samples} samples: {t_cc:.1f} s "
        f"({t_cc / args.samples * 1e3:.2f} ms per sample); agree {cc.agree}, largest relative error "
        f"{max(t.max_rel_err for k, t in cc.terms.items() if k != 'dMdt'):.1e}"
    )
    print(
        f"  of which the model itself: {calls[0]} evaluations ({calls[0] / args.samples:.1f} per sample, for the "
        f"finite differences) at {per_call * 1e6:.0f} us each = {calls[0] * per_call:.1f} s"
    )


if __name__ == "__main__":
    main()
