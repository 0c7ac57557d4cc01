"""The least-recently-used store behind the kept runs and sampled references."""

from __future__ import annotations

from assc_verify._memo import KeptValues


def test_the_least_recently_used_value_goes_first_and_the_robot_is_held() -> None:
    kept = KeptValues(2)
    robots = [object(), object(), object()]
    kept.put(("a", id(robots[0])), 1, keep=robots[0])
    kept.put(("b", id(robots[1])), 2, keep=robots[1])
    assert kept.get(("a", id(robots[0]))) == 1  # a is now the most recent
    kept.put(("c", id(robots[2])), 3, keep=robots[2])
    assert kept.get(("b", id(robots[1]))) is None  # b was the least recently used
    assert kept.get(("a", id(robots[0]))) == 1 and kept.get(("c", id(robots[2]))) == 3
    assert any(entry[0] is robots[0] for entry in kept._items.values())  # the robot lives with its entry
    kept.clear()
    assert kept.get(("a", id(robots[0]))) is None
