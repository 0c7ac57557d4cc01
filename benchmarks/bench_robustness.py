"""Time the robustness sweep of the simulation claims: per point, 64 points on 1 and 2 workers, Dask's overhead.

    python benchmarks/bench_robustness.py [--samples 64] [--claims 'sim.*'] [--skip-one-worker]

Target: a 64-point sweep of every simulation claim within 10 minutes on 2 cores.  The closed loops are
compiled (and cached on disk) before the timing starts; each worker loads them before its first task.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from _targets import target_line

from assc_verify.claims import Inputs
from assc_verify.claims.registry import parts
from assc_verify.robustness import sweep
from assc_verify.robustness.tasks import evaluate, warm_up


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--claims", default="sim.*")
    ap.add_argument("--skip-one-worker", action="store_true", help="only the 2-worker sweep")
    args = ap.parse_args()
    g = parts()["sim"]
    warm_up(["sim"])
    settings = dict(g.settings)
    t0 = time.perf_counter()
    n_plain = 3
    for _ in range(n_plain):  # a plain loop: the defaults' task, in this process
        evaluate(g.judge, Inputs().to_dict(), 0, settings)
    per_point = (time.perf_counter() - t0) / n_plain
    print(f"one design point of the simulation claims (plain loop, this process): {per_point:.2f} s")

    walls = {}
    for workers in [2] if args.skip_one_worker else [1, 2]:
        with tempfile.TemporaryDirectory() as out:
            res = sweep(args.claims, samples=args.samples, workers=workers, out=out, progress=False, figures=False)
        walls[workers] = res.wall_time_s
        tasks = res.points_computed
        print(
            f"{args.samples}-point sweep of {args.claims} on {workers} Dask worker(s): {res.wall_time_s:.1f} s "
            f"({tasks} tasks, {res.wall_time_s / tasks:.2f} s per task; "
            f"{sum(not c.robust for c in res.claims)} of {len(res.claims)} claims fragile)"
        )
        if workers == 1:
            plain = per_point * tasks
            print(f"  Dask overhead against a plain loop of the same tasks: {(res.wall_time_s - plain) / plain:+.1%}")
    if 1 in walls and 2 in walls:
        print(f"speed-up 2 workers / 1 worker: {walls[1] / walls[2]:.2f}x")
    w2 = walls[2]
    per_task_2 = w2 / (args.samples + 1)
    print(
        f"extrapolated: 1000 points on a 16-worker cluster ~ {1001 * per_task_2 * 2 / 16 / 60:.1f} min "
        "(per-task time of this machine, perfect scaling)"
    )
    print(target_line(f"{args.samples}-point sweep, 2 workers", w2, 600.0 * args.samples / 64, "s"))


if __name__ == "__main__":
    main()
