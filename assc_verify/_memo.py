"""A small least-recently-used store for values computed from a robot (runs, sampled references).

Keys hold ``id(robot)`` rather than the robot (a Robot holds arrays and a Pinocchio model, so it is not
hashable); each entry keeps the robot it was computed for, so that id cannot be reused by another robot
while the entry lives.
"""

from __future__ import annotations

import collections
from typing import Any


class KeptValues:
    """Up to ``size`` values, the least recently used dropped first."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._items: collections.OrderedDict[tuple[Any, ...], tuple[Any, Any]] = collections.OrderedDict()

    def get(self, key: tuple[Any, ...]) -> Any:
        """The value under ``key`` (now the most recently used), or None."""
        if key not in self._items:
            return None
        self._items.move_to_end(key)
        return self._items[key][1]

    def put(self, key: tuple[Any, ...], value: Any, keep: Any) -> None:
        """Store ``value`` under ``key``, holding ``keep`` (the robot whose id is in the key) with it."""
        self._items[key] = (keep, value)
        while len(self._items) > self.size:
            self._items.popitem(last=False)

    def clear(self) -> None:
        """Forget every kept value."""
        self._items.clear()
