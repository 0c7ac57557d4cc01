"""The report's jobs on worker processes.

* the scheduler: every job runs once, after the jobs it needs, longest first; its events arrive in
  order; a job's exception reaches the caller as itself; one worker and two give the same values;
* the report: three sections written by two workers and by one give the same results.json, number for
  number (two computations that must agree exactly: the jobs are deterministic and share nothing);
* the stability verification takes precomputed sampled-data limits and refuses malformed ones.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

from assc_verify.claims.parallel import Job, run_jobs
from assc_verify.errors import ArgumentTypeError, OptionError
from assc_verify.robots.scorbot.robot import scorbot


def _toy(job: Job, scale: int, shared: dict, progress) -> int:  # noqa: ANN001
    from assc_verify.compiled import _STATS

    _STATS["memory_hits"] += len(job.key)  # what the job "did", summed by the scheduler
    if job.key.startswith("quiet"):  # no progress line: its end event alone closes it
        return 0
    progress(f"working on {job.key}")
    if job.key == "boom":
        raise ZeroDivisionError("boom job")
    if job.key == "slow":  # its pid, written whole (a worker stopped halfway through a write leaves no file)
        tmp = Path(str(scale)) / "slow.pid.tmp"
        tmp.write_text(str(os.getpid()))
        os.replace(tmp, tmp.with_suffix(""))
        time.sleep(60.0)
    time.sleep(0.01 * job.cost)
    return scale * len(job.key) + sum(shared.values())


JOBS = [Job("a", "A", 3.0), Job("bb", "B", 1.0), Job("ccc", "C", 2.0, needs=("a", "bb")), Job("d", "D", 4.0)]


@pytest.mark.parametrize("workers", [1, 2])
def test_every_job_runs_once_after_what_it_needs(workers: int) -> None:
    events: list[tuple[str, str, str]] = []
    values, pool = run_jobs(
        JOBS, _toy, (10,), workers=workers, on_event=lambda k, key, m, at, cpu: events.append((k, key, m))
    )
    assert values == {"a": 10, "bb": 20, "d": 10, "ccc": 30 + 10 + 20}
    assert pool["workers"] == workers
    assert pool["cache"]["memory_hits"] == len("a" + "bb" + "ccc" + "d")  # the jobs' counts, summed
    assert 0.0 <= pool["start_s"] < 10.0 and pool["unended"] == []
    starts = [key for k, key, _ in events if k == "start"]
    ends = [key for k, key, _ in events if k == "end"]
    assert sorted(starts) == sorted(ends) == ["a", "bb", "ccc", "d"]
    assert starts.index("ccc") > max(ends.index("a"), ends.index("bb"))  # waits for both
    if workers == 1:  # the longest path to the end first: a (3 + ccc's 2) before d (4), though d costs more
        assert starts == ["a", "d", "bb", "ccc"]
    for key in starts:  # per job: start, its line, end
        mine = [k for k, j, _ in events if j == key]
        assert mine == ["start", "line", "end"]


def test_the_queue_is_ordered_by_the_longest_path_to_the_end() -> None:
    """path_costs against the chains worked out by hand: a job's cost plus its longest chain of waiters."""
    from assc_verify.claims.parallel import path_costs

    jobs = [*JOBS, Job("e", "E", 0.5, needs=("ccc",)), Job("f", "F", 1.5, needs=("ccc", "d"))]
    assert path_costs(jobs) == {"a": 6.5, "bb": 4.5, "ccc": 3.5, "d": 5.5, "e": 0.5, "f": 1.5}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_job_raises_its_own_exception(workers: int) -> None:
    with pytest.raises(ZeroDivisionError, match="boom job"):
        run_jobs([Job("boom", "X", 1.0), Job("a", "A", 1.0)], _toy, (1,), workers=workers, on_event=lambda *e: None)


def test_a_failing_job_stops_the_others(tmp_path) -> None:
    t0 = time.perf_counter()
    with pytest.raises(ZeroDivisionError, match="boom job"):
        run_jobs([Job("slow", "S", 9.0), Job("boom", "X", 1.0)], _toy, (tmp_path,), workers=2, on_event=lambda *e: None)
    assert time.perf_counter() - t0 < 30.0  # the 60 s job was not waited for ...
    pid_file = tmp_path / "slow.pid"
    if not pid_file.exists():  # on a loaded machine the failure can stop the slow job before it begins
        return
    pid = int(pid_file.read_text())
    deadline = time.perf_counter() + 10.0
    while _running(pid) and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert not _running(pid)  # ... and its worker does not sleep on in the background


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _events_held_back(monkeypatch, kinds: tuple[str, ...]) -> tuple[list[tuple[str, str]], dict]:
    """Two jobs on two workers whose events of ``kinds`` are held back half a second in the worker: the events
    that arrived and the pool's facts."""
    import threading

    from assc_verify.claims import parallel

    original = parallel._send

    def late(kind: str, key: str, msg: str) -> None:
        if kind in kinds:
            threading.Timer(0.5, original, (kind, key, msg)).start()
        else:
            original(kind, key, msg)

    monkeypatch.setattr(parallel, "_send", late)  # the forked workers inherit it
    events: list[tuple[str, str]] = []
    _, pool = run_jobs(
        [Job("a", "A", 1.0), Job("bb", "B", 1.0)],
        _toy,
        (1,),
        workers=2,
        on_event=lambda k, key, m, at, cpu: events.append((k, key)),
    )
    return events, pool


def test_an_end_event_that_trails_its_result_is_waited_for(monkeypatch) -> None:
    """A worker's end event travels by a queue, its result by another pipe: the scheduler waits for the
    events of every job it submitted.  Here the end events are held back half a second in the worker."""
    events, pool = _events_held_back(monkeypatch, ("end",))
    assert pool["unended"] == [] and {("end", "a"), ("end", "bb")} <= set(events)


def test_a_start_event_that_trails_its_result_is_waited_for(monkeypatch) -> None:
    """The same with every event held back, the start events too: a job whose start has not arrived when its
    result has is still waited for (the scheduler waits for every job it submitted, not only those it saw
    start)."""
    events, pool = _events_held_back(monkeypatch, ("start", "line", "end"))
    ends = sorted(e for e in events if e[0] in ("start", "end"))
    assert pool["unended"] == [] and ends == [("end", "a"), ("end", "bb"), ("start", "a"), ("start", "bb")]


def test_jobs_without_progress_lines_and_no_jobs_at_all() -> None:
    events: list[tuple[str, str]] = []
    jobs = [Job("quiet1", "Q1", 1.0), Job("quiet2", "Q2", 1.0)]
    values, pool = run_jobs(jobs, _toy, (1,), workers=2, on_event=lambda k, key, m, at, cpu: events.append((k, key)))
    assert values == {"quiet1": 0, "quiet2": 0} and pool["unended"] == []
    assert sorted(events) == [("end", "quiet1"), ("end", "quiet2"), ("start", "quiet1"), ("start", "quiet2")]
    values, pool = run_jobs([], _toy, (1,), workers=0, on_event=lambda *e: None)  # a report with no jobs
    assert values == {} and pool["workers"] == 1


def _numbers(x):  # noqa: ANN001, ANN202 - everything but the wall times
    if isinstance(x, dict):
        return {k: _numbers(v) for k, v in x.items() if "wall_time" not in k and not k.endswith("time_s")}
    if isinstance(x, list):
        return [_numbers(v) for v in x]
    return x


def test_two_workers_write_the_report_one_writes(tmp_path, monkeypatch) -> None:
    from assc_verify.report import common, document, sections

    subset = {k: sections.SECTIONS[k] for k in ("model", "parameters", "trajectory")}
    monkeypatch.setattr(sections, "SECTIONS", subset)
    out = {}
    for w in (1, 2):
        opts = common.ReportOptions(samples=200, seed=2, workers=w)
        summary = document.write_report(tmp_path / f"w{w}", opts, None)
        out[w] = json.loads(summary.results_json.read_text())
        assert out[w]["timings"]["workers"] == w
    assert out[1]["claims"] == out[2]["claims"]
    for key in subset:
        a, b = _numbers(out[1]["sections"][key]), _numbers(out[2]["sections"][key])
        assert json.dumps(a).replace(str(tmp_path / "w1"), "") == json.dumps(b).replace(str(tmp_path / "w2"), "")
    with pytest.raises(OptionError, match="workers"):
        common.ReportOptions(workers=0)


def test_the_stability_verification_takes_precomputed_limits() -> None:
    from assc_verify.stability import analyse
    from assc_verify.stability.sampled import SampledLimit

    given = {c: SampledLimit(c, 0.004, 0.00405, 0.005, 1.5, 5e-5, 0.9) for c in ("assc", "asc")}
    res = analyse(examples=2, seed=0, limits=given, robot=scorbot())
    assert res.sampled == given
    with pytest.raises(ArgumentTypeError, match="limits"):
        analyse(examples=2, limits={"assc": given["assc"]}, robot=scorbot())
    with pytest.raises(OptionError, match="limits"):
        analyse(examples=2, sampled=False, limits=given, robot=scorbot())


def _typed(job: Job, shared: dict, progress) -> int:  # noqa: ANN001
    from assc_verify.errors import ResourceError

    raise ResourceError("samples", 99999999999, "must be at most 1,000,000")


def test_a_typed_error_in_a_worker_reaches_the_caller_as_itself() -> None:
    """The library's errors take their data, not a message, so the builtin pickling could not rebuild
    them: the pool broke ("terminated abruptly") instead of passing the error on."""
    from assc_verify.errors import ResourceError

    with pytest.raises(ResourceError, match="samples=99999999999") as info:
        run_jobs([Job("typed", "T", 1.0), Job("a", "A", 1.0)], _typed, (), workers=2, on_event=lambda *e: None)
    assert info.value.option == "samples" and info.value.value == 99999999999


def test_every_library_error_pickles_with_its_data() -> None:
    import importlib
    import pickle
    import pkgutil

    import numpy as np

    import assc_verify
    import assc_verify.errors as errors
    from assc_verify.embedded.host import BuildError
    from assc_verify.embedded.target import ToolchainMissing
    from assc_verify.simulation.engines import EngineSupportError
    from assc_verify.simulation.result import DivergenceError

    made = [
        errors.ParameterError("kappa3", -1.0, "must be positive"),
        errors.UrdfError("a.urdf", "no robot"),
        errors.StructureError("a.urdf", "two joints"),
        errors.ShapeError("M", (2, 2), "(3, 3)"),
        errors.OptionError("samples", 0, "must be at least 1"),
        errors.ResourceError("samples", 10**12, "must be at most 1,000,000"),
        errors.ArgumentTypeError("robot", "ur5", "a Robot"),
        errors.KinematicsError(0.5, [1.0, 2.0, 3.0], "no solution"),
        errors.UnreachableError(0.5, [1.0, 2.0, 3.0], "too far"),
        errors.SingularityError(None, [0.0, 0.0, 0.0], "singular"),
        errors.JointLimitError(1.0, [0.0, 0.0, 0.0], "beyond the limit"),
        errors.UserModelError("m.py:f", "no such function"),
        errors.ComplexArrayError("phi", [1j]),
        errors.InfeasibleError("S3zz", -2.4e-4, "a second moment must be >= 0"),
        errors.EngineRefusedError("MuJoCo", "two_link_planar", "inertia must have positive eigenvalues"),
        DivergenceError(1.25, np.arange(3.0)),
        EngineSupportError("engine", "fast", "cannot run ur5"),
        BuildError("no C compiler found (cc, gcc or clang)"),
        ToolchainMissing("arm-none-eabi-gcc not installed"),
    ]
    for mod in pkgutil.walk_packages(assc_verify.__path__, "assc_verify."):  # every error class defined
        importlib.import_module(mod.name)
    covered = {type(e) for e in made}
    every = set()
    todo = [errors.AsscError]
    while todo:
        c = todo.pop()
        if c.__module__.startswith("assc_verify"):
            every.add(c)
        todo += c.__subclasses__()
    assert every - covered <= {errors.AsscError}, f"not covered here: {every - covered - {errors.AsscError}}"
    for e in made:
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is type(e) and str(back) == str(e)
        assert {k: str(v) for k, v in vars(back).items()} == {k: str(v) for k, v in vars(e).items()}


def test_the_plan_runs_the_long_horizon_seeds_as_jobs_the_stability_part_waits_for() -> None:
    from assc_verify.claims.plan import plan

    jobs = {j.key: j for j in plan(["model", "stability"], sampled=True, horizon=(0, 3))}
    assert set(jobs) == {"model", "stability", "sampled.assc", "sampled.asc", "horizon.0", "horizon.3"}
    assert set(jobs["stability"].needs) == {"sampled.assc", "sampled.asc", "horizon.0", "horizon.3"}
    assert jobs["model"].needs == () and "long horizon" in jobs["horizon.3"].label
    assert {j.key for j in plan(["model"], sampled=True, horizon=(0,))} == {"model"}  # no stability: no extras
