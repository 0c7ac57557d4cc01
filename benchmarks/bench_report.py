"""Time the whole report, per job and per step (wall and CPU), with a warm and (optionally) an empty compiled-code
cache, and an unchanged rerun that reuses the stored results.

    python benchmarks/bench_report.py [--cold] [--profile] [--top 10] [--workers N] [--pool] [--robot NAME]

Prints the machine's size and load, the report's total wall time against the targets (warm, no stored results:
30 s; cold: 60 s; an unchanged rerun: 5 s) with the ratio, the worker processes, each job's wall and CPU time
(its sections, and the jobs that run beside them), the slowest steps (a step is the stretch between two
progress lines; see ``results.json``'s ``timings``), and what the caches saved (compiled functions loaded or
reused, simulations reused, stored results reused).  Every run stores its results in a temporary folder of its
own (``ASSC_VERIFY_RESULTS``), so the first is computed whole; the rerun then reads them.  ``--cold`` first runs
the report with an empty compiled-code cache too (``ASSC_VERIFY_CACHE``), which includes every C compilation.
``--profile`` runs each job under cProfile (``ASSC_VERIFY_PROFILE``) and prints its top functions by own time.
``--workers 1`` times the serial report.  ``--robot ur5`` times ``assc-verify report --robot ur5`` instead (the
same sections on that robot; no target).  ``--pool`` only measures the start-up of the two worker machineries
the report could use (a process pool and a local Dask cluster, 2 workers each, up to the first task's result).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"warm": 30.0, "cold": 60.0, "rerun": 5.0}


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


def _profile(folder: Path, top: int) -> None:
    """Each job's top functions by own time, from the cProfile statistics the report's jobs wrote."""
    import pstats

    for prof in sorted(folder.glob("*.prof")):
        st = pstats.Stats(str(prof))
        rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:top]  # type: ignore[attr-defined]
        total = sum(v[2] for v in st.stats.values())  # type: ignore[attr-defined]
        print(f"  profile of {prof.stem} ({total:.1f} s of own time in all):")
        for (file, line, name), (_cc, _nc, tt, ct, _callers) in rows:
            print(f"    {tt:6.2f} s own  {ct:6.2f} s with callees  {name} ({Path(file).name}:{line})")


def _run(
    label: str, env: dict[str, str], top: int, workers: int | None, robot: str | None = None,
    profile: bool = False,
) -> None:  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report"
        if profile:
            env = {**env, "ASSC_VERIFY_PROFILE": str(Path(tmp) / "profile")}
        t0 = time.perf_counter()
        extra = ([] if workers is None else ["--workers", str(workers)]) + ([] if robot is None else ["--robot", robot])
        subprocess.run([sys.executable, "-m", "assc_verify.cli", "report", "--out", str(out), "--quiet", *extra],
                       env=env, check=True, stdout=subprocess.DEVNULL)  # fmt: skip
        wall = time.perf_counter() - t0
        import json

        res = json.loads(next(out.rglob("results.json")).read_text())
        t = res["timings"]
        if profile:
            _profile(Path(tmp) / "profile", top)
    if robot is not None:
        s = res["summary"]
        print(f"report --robot {robot}, {label}: {wall:.1f} s (process; {t['total_s']:.1f} s inside); "
              f"{len(res['claims'])} claims: {s['confirmed']} confirmed, {s['refuted']} refuted, "
              f"{s['not checkable']} not checkable")  # fmt: skip
    else:
        target = TARGETS[label]
        print(f"report, {label}: {wall:.1f} s (process; {t['total_s']:.1f} s inside); target {target:g} s, "
              f"ratio {wall / target:.2f}")  # fmt: skip
    print(f"  {t.get('workers', 1)} worker processes ({t.get('pool', 'in process')}); jobs (wall, CPU):")
    cpu = t.get("jobs_cpu_s", {})
    for key, s in t.get("jobs_s", t["sections_s"]).items():
        print(f"  {key:<13} {s:6.1f} s  {cpu.get(key, float('nan')):6.1f} s")
    c = t.get("cache", {})
    print(f"  compiled functions: {c.get('disk_hits', 0):.0f} loaded from disk, {c.get('compiled', 0):.0f} compiled, "
          f"{c.get('memory_hits', 0):.0f} reused in memory; simulations: {c.get('simulations_run', 0):.0f} run, "
          f"{c.get('simulations_reused', 0):.0f} reused; stored results: {c.get('stored_reused', 0):.0f} reused, "
          f"{c.get('stored_computed', 0):.0f} computed")  # fmt: skip
    print(f"  slowest {top} steps (wall, CPU):")
    for s in sorted(t["steps"], key=lambda s: -s["seconds"])[:top]:
        print(f"    {s['seconds']:6.1f} s {s.get('cpu_s', float('nan')):6.1f} s  {s['section']}: {s['step'][:80]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="also run with an empty compiled-code cache first")
    ap.add_argument("--profile", action="store_true", help="run each job under cProfile and print its top functions")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--workers", type=int, default=None, help="the report's worker processes (default its own)")
    ap.add_argument("--pool", action="store_true", help="only time the start-up of the worker machineries")
    ap.add_argument("--robot", default=None, help="time the report on this robot instead of the paper's")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f} (1 min)")
    if args.pool:
        _pools()
        return
    env = {**os.environ, "MPLBACKEND": "Agg"}
    with tempfile.TemporaryDirectory() as store:
        env["ASSC_VERIFY_RESULTS"] = store
        if args.cold:
            with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as cold_store:
                cold = {**env, "ASSC_VERIFY_CACHE": cache, "ASSC_VERIFY_RESULTS": cold_store}
                _run("cold", cold, args.top, args.workers, args.robot, args.profile)
        _run("warm", env, args.top, args.workers, args.robot, args.profile)
        _run("rerun", env, args.top, args.workers, args.robot)


if __name__ == "__main__":
    main()
