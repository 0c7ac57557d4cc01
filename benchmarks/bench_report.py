"""Time the whole report, per section and per step, with a warm and (optionally) an empty compiled-code cache.

    python benchmarks/bench_report.py [--cold] [--top 10] [--workers N] [--pool] [--robot NAME]

Prints the machine's size, the report's total wall time against the 60 s (warm) and 80 s (cold)
targets with the ratio, the worker processes, each job's time (its sections, and the sampled-data
bisections that run beside them), the slowest steps (a step is the stretch between two progress lines;
see ``results.json``'s ``timings``), and what the caches saved (compiled functions loaded or reused,
simulations reused).  ``--cold`` first runs the report with an empty cache in a temporary folder
(``ASSC_VERIFY_CACHE``), which includes every C compilation.  ``--workers 1`` times the serial report.
``--robot ur5`` times ``assc-verify report --robot ur5`` instead (the same sections on that robot; no target).
``--pool`` only measures the start-up of the two worker machineries the report could use (a process
pool and a local Dask cluster, 2 workers each, up to the first task's result).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"warm": 60.0, "cold": 80.0}


def _pools() -> None:
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    from assc_verify.cluster import dask_client

    t0 = time.perf_counter()
    with ProcessPoolExecutor(2, mp_context=get_context("fork")) as pool:
        pool.submit(os.getpid).result()
        t_pool = time.perf_counter() - t0
    t0 = time.perf_counter()
    with dask_client(2) as (client, _where):
        client.submit(os.getpid, pure=False).result()
        t_dask = time.perf_counter() - t0
    print(f"worker start-up to the first result, 2 workers: process pool (fork) {t_pool:.3f} s, "
          f"Dask LocalCluster {t_dask:.2f} s")  # fmt: skip


def _run(label: str, env: dict[str, str], top: int, workers: int | None, robot: str | None = None) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report"
        t0 = time.perf_counter()
        extra = ([] if workers is None else ["--workers", str(workers)]) + ([] if robot is None else ["--robot", robot])
        subprocess.run([sys.executable, "-m", "assc_verify.cli", "report", "--out", str(out), "--quiet", *extra],
                       env=env, check=True, stdout=subprocess.DEVNULL)  # fmt: skip
        wall = time.perf_counter() - t0
        import json

        res = json.loads(next(out.rglob("results.json")).read_text())
        t = res["timings"]
    if robot is not None:
        s = res["summary"]
        print(f"report --robot {robot}, {label} cache: {wall:.1f} s (process; {t['total_s']:.1f} s inside); "
              f"{len(res['claims'])} claims: {s['confirmed']} confirmed, {s['refuted']} refuted, "
              f"{s['not checkable']} not checkable")  # fmt: skip
    else:
        target = TARGETS[label]
        print(f"report, {label} cache: {wall:.1f} s (process; {t['total_s']:.1f} s inside); target {target:g} s, "
              f"ratio {wall / target:.2f}")  # fmt: skip
    print(f"  {t.get('workers', 1)} worker processes ({t.get('pool', 'in process')}); jobs:")
    for key, s in t.get("jobs_s", t["sections_s"]).items():
        print(f"  {key:<13} {s:6.1f} s")
    c = t.get("cache", {})
    print(f"  compiled functions: {c.get('disk_hits', 0):.0f} loaded from disk, {c.get('compiled', 0):.0f} compiled, "
          f"{c.get('memory_hits', 0):.0f} reused in memory; simulations: {c.get('simulations_run', 0):.0f} run, "
          f"{c.get('simulations_reused', 0):.0f} reused")  # fmt: skip
    print(f"  slowest {top} steps:")
    for s in sorted(t["steps"], key=lambda s: -s["seconds"])[:top]:
        print(f"    {s['seconds']:6.1f} s  {s['section']}: {s['step'][:90]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="also run with an empty compiled-code cache first")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--workers", type=int, default=None, help="the report's worker processes (default its own)")
    ap.add_argument("--pool", action="store_true", help="only time the start-up of the worker machineries")
    ap.add_argument("--robot", default=None, help="time the report on this robot instead of the paper's")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores")
    if args.pool:
        _pools()
        return
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if args.cold:
        with tempfile.TemporaryDirectory() as cache:
            _run("cold", {**env, "ASSC_VERIFY_CACHE": cache}, args.top, args.workers, args.robot)
    _run("warm", env, args.top, args.workers, args.robot)


if __name__ == "__main__":
    main()
