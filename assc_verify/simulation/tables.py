"""A joint reference tabulated at the compiled loop's stage times, ahead of the loop.

The reference does not depend on the state, so the compiled loop does not compute it: :class:`ReferenceTables`
computes a :class:`~assc_verify.kinematics.references.ReferenceSource` at every RK4 stage time of the run, by
the loop's own time recursion, on a second thread one block ahead of the loop, and keeps the tables of recent
scenarios for the runs that share them (other seeds, laws, loads).
"""

from __future__ import annotations

import functools
import threading
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import CompiledFunction, SampleMap, compile_function
from assc_verify.kinematics.references import ReferenceSource
from assc_verify.simulation.blocks import BLOCK

Array = NDArray[np.float64]

# ---------------------------------------------------------------------------------------------------------------

_FUNCTIONS: dict[tuple[Any, ...], ca.Function] = {}


def _source_function(source: ReferenceSource) -> ca.Function:
    if source.structure not in _FUNCTIONS:
        _FUNCTIONS[source.structure] = source.function()
    return _FUNCTIONS[source.structure]


def reference_step_function(ref: ca.Function) -> ca.Function:
    """(t, h, r) -> (t + h, [phi_d; dphi_d; ddphi_d at t + h/2; the same at t + h]) (6n,), from a source's
    :meth:`~ReferenceSource.function` ``ref``.

    The reference one RK4 step of the loop needs besides the one at t (which the loop carries from the
    step before): its stages are at t, t + h/2 (twice) and t + h, and these are the loop's own
    expressions for those times, so a table built by repeating this step holds the reference at exactly
    the times the loop reaches.
    """
    t, h, r = ca.SX.sym("t"), ca.SX.sym("h"), ca.SX.sym("r", ref.size1_in(1))
    mid, end = ref(t + 0.5 * h, r), ref(t + h, r)
    return ca.Function("reference_step", [t, h, r], [t + h, ca.vertcat(*mid, *end)])


@functools.lru_cache(maxsize=8)
def _initial_function(structure: tuple[Any, ...]) -> CompiledFunction:
    return compile_function(_FUNCTIONS[structure])


def initial_reference(source: ReferenceSource) -> Array:
    """[phi_d; dphi_d; ddphi_d] at t = 0 (3n,), compiled like the tables that carry it on."""
    _source_function(source)
    out = _initial_function(source.structure).function(0.0, source.vector())
    return np.concatenate([np.asarray(v).ravel() for v in out])


@functools.lru_cache(maxsize=8)
def _table_function(structure: tuple[Any, ...], steps: int) -> CompiledFunction:
    """(t0, h, r) -> (t after the steps, the (6n, steps) table): ``steps`` reference steps."""
    one = reference_step_function(_FUNCTIONS[structure])
    acc = one.mapaccum(steps)
    t0, h, r = ca.MX.sym("t0"), ca.MX.sym("h"), ca.MX.sym("r", one.size1_in(2))
    ts, table = acc(t0, ca.repmat(h, 1, steps), ca.repmat(r, 1, steps))
    return compile_function(ca.Function(f"reference_table_{structure[0]}_{steps}", [t0, h, r], [ts[-1], table]))


class ReferenceTables:
    """The reference at every RK4 stage time of a run, block by block (the compiled loop's input).

    Block b holds, for each of its ``steps_per_log * BLOCK`` steps, the reference at t + h/2 and at
    t + h (:func:`reference_step_function`), column by column, from the time the block before ended at
    (block 0 from t = 0, where the run starts).  Asking for block b hands back block b and starts block
    b + 1 on a second thread, so that it is ready when the loop gets there.

    Tables are kept for the runs after this one (:data:`TABLE_BUDGET_BYTES` in all, the least recently
    used scenario dropped first): the reference depends only on the step and the source, so runs of other
    seeds, laws or loads use the same blocks.

    Args:
        source: the reference.
        h: the RK4 step [s].
        steps_per_log: RK4 steps per logging interval.
        n_blocks: blocks the run needs (the last may be partly used).
    """

    def __init__(self, source: ReferenceSource, h: float, steps_per_log: int, n_blocks: int) -> None:
        _source_function(source)
        vec = np.asarray(source.vector(), dtype=float)
        self._args = (float(h), vec)
        self._steps = steps_per_log * BLOCK
        self._map = SampleMap(_table_function(source.structure, self._steps).function, 1)
        self.n_blocks = n_blocks
        key = (source.structure, self._args[0], steps_per_log, vec.tobytes())
        with _TABLES_LOCK:
            self._blocks = _TABLES.pop(key, [])  # [(table (6n, steps), t at its end)], the blocks computed so far
            _TABLES[key] = self._blocks  # most recently used last
        self.reused = len(self._blocks)
        self._pending: tuple[int, Future[tuple[np.ndarray, float]]] | None = None  # (block index, its future)
        self._pool: ThreadPoolExecutor | None = None

    def _compute(self, t0: float) -> tuple[np.ndarray, float]:
        h, vec = self._args
        t_end, table = self._map(t0, h, vec)
        return table[0], float(t_end[0])

    def _add(self, index: int, block: tuple[np.ndarray, float]) -> None:
        with _TABLES_LOCK:  # a run on another thread may have added the same block meanwhile
            if len(self._blocks) == index:
                self._blocks.append(block)

    def block(self, b: int) -> np.ndarray:
        """The (6n, steps_per_log * BLOCK) table of block b (blocks are asked for in order)."""
        while len(self._blocks) <= b:
            nxt = len(self._blocks)
            if self._pending is not None:
                (index, done), self._pending = self._pending, None
                self._add(index, done.result())
            else:
                self._add(nxt, self._compute(0.0 if nxt == 0 else self._blocks[-1][1]))
        if b + 1 < self.n_blocks and len(self._blocks) == b + 1 and self._pending is None:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(1, thread_name_prefix="reference-table")
            self._pending = (b + 1, self._pool.submit(self._compute, self._blocks[-1][1]))
        return self._blocks[b][0]

    def close(self) -> None:
        """Wait for a block being computed (kept for the next run), stop the thread, apply the budget."""
        if self._pending is not None:
            (index, done), self._pending = self._pending, None
            self._add(index, done.result())
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        with _TABLES_LOCK:
            size = sum(tab.nbytes for blocks in _TABLES.values() for tab, _ in blocks)
            while size > TABLE_BUDGET_BYTES and _TABLES:
                _, dropped = _TABLES.popitem(last=False)
                size -= sum(tab.nbytes for tab, _ in dropped)


TABLE_BUDGET_BYTES = 128 * 2**20
"""Bytes of reference tables kept between runs (a 50 s run at the paper's step needs 36 MB)."""
_TABLES: OrderedDict[tuple[Any, ...], list[tuple[np.ndarray, float]]] = OrderedDict()
_TABLES_LOCK = threading.Lock()
