"""The worker pool of independent solver calls: same results and order as in this process, errors as
themselves, and the first accepted result."""

from __future__ import annotations

import os

import pytest

from assc_verify._workers import WorkerPool, default_workers
from assc_verify.errors import OptionError


def _square(x: int) -> int:
    return x * x


def _pid(_: int) -> int:
    return os.getpid()


def _fails(x: int) -> int:
    if x == 3:
        raise OptionError("x", x, "three is refused")
    return x


@pytest.mark.parametrize("workers", [1, 2])
def test_map_keeps_the_order_of_the_calls(workers) -> None:
    with WorkerPool(workers) as pool:
        assert pool.map(_square, range(10)) == [x * x for x in range(10)]


def test_two_workers_are_other_processes_and_one_is_this_one() -> None:
    with WorkerPool(2) as pool:
        assert os.getpid() not in set(pool.map(_pid, range(4)))
    with WorkerPool(1) as pool:
        assert set(pool.map(_pid, range(4))) == {os.getpid()}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_calls_error_arrives_as_itself(workers) -> None:
    with pytest.raises(OptionError, match="three is refused"), WorkerPool(workers) as pool:
        pool.map(_fails, range(6))


@pytest.mark.parametrize("workers", [1, 2])
def test_first_returns_an_accepted_result_or_none(workers) -> None:
    calls = [(x,) for x in range(8)]
    with WorkerPool(workers) as pool:
        got = pool.first(_square, calls, lambda y: y >= 9)
        assert got is not None and got >= 9 and got in {x * x for x in range(8)}
        assert pool.first(_square, calls, lambda y: y > 100) is None
        assert pool.first(_square, [], lambda y: True) is None
    with WorkerPool(1) as pool:  # in this process, the calls run in order: the first accepted is 3 * 3
        assert pool.first(_square, calls, lambda y: y >= 9) == 9


def test_default_workers_and_fewer_than_one() -> None:
    assert default_workers() == (2 if (os.cpu_count() or 1) >= 2 else 1)
    assert WorkerPool(0).workers == 1


def _mark_and_wait(index: int, folder: str, seconds: float) -> int:
    """Sleep, then leave a file named after the call: which calls ran, and ran to the end."""
    import pathlib
    import time

    time.sleep(seconds)
    (pathlib.Path(folder) / str(index)).write_text("done")
    return index


def test_first_keeps_at_most_workers_calls_and_lets_the_running_one_finish(tmp_path) -> None:
    """With two workers, call 0 (fast, accepted) and call 1 (slower) are the only calls started, in the
    order given; call 1 is still running when first() returns and finishes before the pool's exit."""
    calls = [(0, str(tmp_path), 0.05), *((i, str(tmp_path), 0.5) for i in range(1, 6))]
    with WorkerPool(2) as pool:
        assert pool.first(_mark_and_wait, calls, lambda i: i == 0) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["0", "1"]


def test_an_error_stops_the_other_calls_instead_of_waiting_for_them(tmp_path) -> None:
    """Call 0 fails at once while call 1 sleeps for 3 s: the pool's exit terminates call 1 (its file never
    appears) and takes far less than its 3 s."""
    import time

    t0 = time.perf_counter()
    with pytest.raises(OptionError), WorkerPool(2) as pool:
        pool.map(_fails_or_waits, [3, 1, 2], [str(tmp_path)] * 3)
    assert time.perf_counter() - t0 < 2.0
    time.sleep(3.5)
    assert list(tmp_path.iterdir()) == []


def _fails_or_waits(x: int, folder: str) -> int:
    if x == 3:
        raise OptionError("x", x, "three is refused")
    return _mark_and_wait(x, folder, 3.0)


_MARK = {"value": 0}


def _read_mark(_: int) -> int:
    return _MARK["value"]


def test_workers_are_forked_where_the_platform_can(monkeypatch) -> None:
    """A value set in this process after import reaches forked workers (a spawned worker imports the
    module again and sees its initial value)."""
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():  # Windows: WorkerPool spawns, by design
        pytest.skip("checks forked workers; this platform cannot fork, so the pool spawns them instead")
    monkeypatch.setitem(_MARK, "value", 42)
    with WorkerPool(2) as pool:
        assert pool.map(_read_mark, range(2)) == [42, 42]


@pytest.mark.parametrize("workers", [1, 2])
def test_map_refuses_iterables_of_different_lengths(workers) -> None:
    with pytest.raises(ValueError), WorkerPool(workers) as pool:
        pool.map(_square, range(3), range(2))
    with WorkerPool(workers) as pool:
        assert pool.map(_square, []) == []


@pytest.mark.parametrize(("cores", "expected"), [(1, 1), (2, 2), (8, 2), (None, 1)])
def test_default_workers_by_core_count(monkeypatch, cores, expected) -> None:
    monkeypatch.setattr(os, "cpu_count", lambda: cores)
    assert default_workers() == expected


def _pool_inside(q) -> None:  # type: ignore[no-untyped-def]
    try:
        with WorkerPool(2) as pool:
            q.put(pool.map(_pid, range(2)) + [os.getpid()])
    except BaseException as exc:  # pragma: no cover - the failure this test looks for
        q.put(repr(exc))


def test_a_daemonic_process_runs_the_calls_itself() -> None:
    """A daemonic process may not start children: there the pool runs the calls in that process."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    q = ctx.Queue()
    proc = ctx.Process(target=_pool_inside, args=(q,), daemon=True)
    proc.start()
    got = q.get(timeout=60)
    proc.join(timeout=60)
    assert isinstance(got, list) and got[0] == got[1] == got[2], got


def test_an_interrupt_while_the_pool_waits_for_a_running_call_stops_its_workers(tmp_path) -> None:
    """first() returns while call 1 (10 s) still runs, so the pool's exit waits for it; Ctrl-C during that
    wait (SIGALRM raising KeyboardInterrupt after 0.3 s) terminates the workers instead of leaving them and
    the pool's manager thread to the interpreter's exit (call 1's file never appears; the workers are gone)."""
    import signal
    import time

    def interrupt(*_: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    t0 = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt), WorkerPool(2) as pool:
            calls = [(0, str(tmp_path), 0.0), (1, str(tmp_path), 10.0)]
            assert pool.first(_mark_and_wait, calls, lambda i: i == 0) == 0
            assert pool._pool is not None
            procs = list(pool._pool._processes.values())
            signal.setitimer(signal.ITIMER_REAL, 0.3)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
    assert time.perf_counter() - t0 < 8.0  # the exit did not wait for call 1's 10 s
    deadline = time.monotonic() + 10.0  # a forked copy of a large test process can take a while to go
    while any(p.is_alive() for p in procs) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert procs and not any(p.is_alive() for p in procs)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["0"]
