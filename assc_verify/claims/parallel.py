"""The report's independent jobs, run on the machine's cores (planned by :mod:`assc_verify.claims.plan`).

A job is a section, or one of the two sampled-data bisections (ASSC and ASC: compiled-engine runs, their ends
rerun on the reference engine) that the stability section then reads instead of computing them itself.  The
jobs share nothing but the output folder: each receives the options and the robot resolved once by the
report, and returns its value.  The queue is ordered longest first (expected costs measured on a 2-core
machine), and the stability section waits for its two bisections.

Workers: a :class:`concurrent.futures.ProcessPoolExecutor`, one process per core. The robustness sweep uses
a Dask ``LocalCluster`` for the same kind of work; for the report's nine jobs a process pool is the better
fit: it starts in about 0.01 s against Dask's 0.5 s and more (``benchmarks/bench_report.py --pool`` measures
both on the machine), and needs no retries, task graph or dashboard. The start method is ``fork`` where the
platform has it (Linux): the workers inherit the imported modules, the robot and the compiled functions
already loaded, and a script that calls :func:`~assc_verify.report.write_report` needs no ``if __name__ ==
"__main__"`` guard. Elsewhere it is ``spawn``, which needs that guard in scripts. Progress lines of the
workers come back through a queue and are printed as they arrive, with the time since the report began and
the job that wrote them.
"""

from __future__ import annotations

import multiprocessing
import os
import queue as _queue
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from assc_verify._workers import start_method, stop, worker_init

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Job:
    """One unit of the report.

    Attributes:
        key: the section's key, or ``sampled.<controller>``.
        label: the progress line that announces it.
        cost: expected wall time on a 2-core machine [s] (only orders the queue).
        needs: keys of the jobs whose values it reads.
    """

    key: str
    label: str
    cost: float
    needs: tuple[str, ...] = ()


_QUEUE: Any = None


def _init(q: Any) -> None:
    global _QUEUE
    worker_init()
    _QUEUE = q
    os.environ.setdefault("OMP_NUM_THREADS", "1")


def _send(kind: str, key: str, msg: str) -> None:
    if _QUEUE is not None:
        _QUEUE.put((kind, key, msg, time.time(), time.process_time()))


def run_job(
    job: Job, runner: Callable[..., Any], args: tuple[Any, ...], shared: dict[str, Any], line: Progress
) -> tuple[Any, dict]:
    """Run one job in this process (a worker or the report's own), its progress lines to ``line``: (value,
    what it did: compiled functions loaded, compiled or reused, simulations run or reused, and stored results
    reused, computed or refused).  With ``$ASSC_VERIFY_PROFILE`` set to a folder, the job runs under cProfile
    and its statistics are written there as ``<job>.prof``."""
    from assc_verify.claims.stored import store_stats
    from assc_verify.compiled import cache_stats
    from assc_verify.simulation.run import run_cache_stats

    def counts() -> dict[str, float]:
        runs = run_cache_stats()
        return {**cache_stats(), **store_stats(), "simulations_run": runs["runs"], "simulations_reused": runs["reused"]}

    before = counts()
    folder = os.environ.get("ASSC_VERIFY_PROFILE")
    if folder:  # a profile of the job (benchmarks/bench_report.py --profile reads it)
        import cProfile

        with cProfile.Profile() as prof:
            value = runner(job, *args, shared, line)
        os.makedirs(folder, exist_ok=True)
        prof.dump_stats(os.path.join(folder, f"{job.key}.prof"))
    else:
        value = runner(job, *args, shared, line)
    after = counts()
    return value, {k: after[k] - before[k] for k in after}


def _remote(job: Job, runner: Callable[..., Any], args: tuple[Any, ...], shared: dict[str, Any]) -> tuple[Any, dict]:
    _send("start", job.key, job.label)
    try:
        return run_job(job, runner, args, shared, lambda msg: _send("line", job.key, msg))
    finally:
        _send("end", job.key, "")


def path_costs(jobs: Sequence[Job]) -> dict[str, float]:
    """Each job's cost plus the longest chain of costs of the jobs that wait for it, directly or not (the
    "upward rank" of list scheduling): ready jobs start in its order, so a job another waits for starts before
    an independent one of the same cost, and the waiting job is not left for the end."""
    waiting: dict[str, list[Job]] = {j.key: [] for j in jobs}
    for j in jobs:
        for n in j.needs:
            if n in waiting:
                waiting[n].append(j)
    rank: dict[str, float] = {}

    def of(j: Job) -> float:
        if j.key not in rank:
            rank[j.key] = j.cost + max((of(w) for w in waiting[j.key]), default=0.0)
        return rank[j.key]

    for j in jobs:
        of(j)
    return rank


def run_jobs(
    jobs: list[Job],
    runner: Callable[..., Any],
    args: tuple[Any, ...],
    *,
    workers: int,
    on_event: Callable[[str, str, str, float, float], None],
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run every job, ``workers`` at a time, each after the jobs it needs.

    ``runner(job, *args, shared, progress)`` computes a job's value; ``shared`` holds the values of the jobs
    in ``job.needs``.  ``on_event(kind, key, message, wall_clock, cpu)`` receives ``start``, ``line`` and
    ``end`` events as they happen, with the CPU time of the process that runs the job
    (``time.process_time()``; in this process when ``workers`` is 1, where a job's own pool's processes are not
    counted).  Returns (values by key, pool facts: kind, workers, start-up seconds, under
    ``cache`` the compiled-code and simulation counts summed over the jobs, and under ``unended`` the jobs
    whose end event never arrived, which should be none).
    """
    values: dict[str, Any] = {}
    cache: dict[str, float] = {}
    rank = path_costs(jobs)
    pending = sorted(jobs, key=lambda j: -rank[j.key])

    def ready() -> Job | None:
        for j in pending:
            if all(n in values for n in j.needs):
                pending.remove(j)
                return j
        return None

    def add(counts: dict[str, float]) -> None:
        for k, v in counts.items():
            cache[k] = cache.get(k, 0) + v

    if workers <= 1:
        while pending:
            j = ready()
            if j is None:  # pragma: no cover - the report's jobs have no cycles
                raise RuntimeError(f"jobs wait on each other: {[p.key for p in pending]}")
            on_event("start", j.key, j.label, time.time(), time.process_time())

            def line(msg: str, key: str = j.key) -> None:
                on_event("line", key, msg, time.time(), time.process_time())

            values[j.key], counts = run_job(j, runner, args, {n: values[n] for n in j.needs}, line)
            add(counts)
            on_event("end", j.key, "", time.time(), time.process_time())
        return values, {"pool": "none (in this process)", "workers": 1, "start_s": 0.0, "cache": cache, "unended": []}

    method = start_method()
    ctx = multiprocessing.get_context(method)
    q = ctx.Queue()
    submitted: set[str] = set()
    ended: set[str] = set()  # jobs whose end event arrived

    def relay(kind: str, key: str, msg: str, at: float, cpu: float) -> None:
        if kind == "end":
            ended.add(key)
        on_event(kind, key, msg, at, cpu)

    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init, initargs=(q,)) as pool:
        start_s = time.perf_counter() - t0
        running: dict[Future, Job] = {}

        def fill() -> None:
            while len(running) < workers:
                j = ready()
                if j is None:
                    return
                running[pool.submit(_remote, j, runner, args, {n: values[n] for n in j.needs})] = j
                submitted.add(j.key)

        def drain(timeout: float) -> None:
            try:
                while True:
                    relay(*q.get(timeout=timeout))
                    timeout = 0.0
            except _queue.Empty:
                pass

        try:
            fill()
            while running:
                done, _ = wait(list(running), timeout=0.1, return_when=FIRST_COMPLETED)
                drain(0.0)
                for f in done:
                    j = running.pop(f)
                    values[j.key], counts = f.result()  # a job's exception surfaces here, as itself
                    add(counts)
                fill()
            # a job's events may trail its result (a worker's queue is flushed by a thread of its own): wait
            # for the end event of every job that ran, its start event included, not only of those started
            deadline = time.perf_counter() + 10.0
            while submitted - ended and time.perf_counter() < deadline:
                drain(0.05)
        except BaseException:
            stop(pool)  # a failed job (or Ctrl-C) ends the report: the other jobs are stopped, not waited for
            raise
    facts = {"pool": f"process pool ({method})", "workers": workers, "start_s": start_s, "cache": cache}
    return values, {**facts, "unended": sorted(submitted - ended)}
