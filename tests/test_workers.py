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
