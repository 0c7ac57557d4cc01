"""Branch and bound for the supremum (or infimum) of a scalar over a box, with a certified bound.

A found maximum is a lower estimate of the true maximum; this search returns both sides:

* ``found``: the best value at a point it evaluated (on arb balls, so it is a certified *lower* bound of the
  supremum: the function does reach at least that much);
* ``bound``: the largest interval upper bound (:mod:`assc_verify.certify.interval`) over the boxes still open
  when it stops, a certified *upper* bound of the supremum.

Boxes are taken best-first (largest upper bound first; a half keeps its parent's bound where its own is worse,
since the parent's holds on it too: the mean-value form and the preconditioned eigenvalue bounds are not
inclusion-isotone) and split in two along the side of the largest smear
(|df/dx_i| bounded over the box times the side's width: the share of the enclosure's width a side can be
charged with, from the mean-value form's Jacobian, as in Kearfott's branch and bound), or, where no Jacobian
was enclosed, along their widest side (measured in units of the initial box's sides); a box whose upper bound
is below ``found`` is dropped.  The search stops when
the relative gap (bound - found) / max(|found|, |bound|) reaches ``rtol`` (default 1 %), or the gap reaches
``atol``, or, given a threshold ``decide``, as soon as the bound is below it or a found value above it (the
sign of sup - decide is then known), or after ``max_boxes`` boxes; the result says which.  A box bound of -inf
(+inf for ``min``) drops the box: a box wholly outside the set searched.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify._check import integer, real_number
from assc_verify.certify.interval import IntervalFunction, OperationUse, describe_operations, operations_used
from assc_verify.certify.operations import bounds
from assc_verify.errors import ArgumentTypeError, OptionError

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BoundResult:
    """A certified bracket of the supremum (``sense="max"``) or the infimum (``"min"``) of a scalar over a box.

    Attributes:
        sense: ``"max"`` or ``"min"``.
        found: the best value at an evaluated point (a certified inner bound: the function attains at least it
            for ``max``, at most it for ``min``).
        bound: the certified outer bound (no point of the box exceeds it for ``max``, goes below it for ``min``).
        argbest: the point where ``found`` was attained.
        gap: relative gap |bound - found| / max(|found|, |bound|, 1e-300).
        boxes: boxes enclosed.
        open_boxes: boxes left when it stopped.
        converged: the gap reached the tolerance (False: the box budget ran out first).
        wall_time_s: [s].
        leaves: with ``keep_leaves``, every box the search ended with, (lower, upper, its bound) each: the open
            ones and the ones dropped because their bound could not beat ``found`` (the paving); empty otherwise.
        operations: the assumptions the bound holds under: every operation of the enclosed functions and how it
            was enclosed, with the boxes on which the mean-value form was withheld for it
            (:class:`~assc_verify.certify.interval.OperationUse`).
        trace: how the bracket closed: (boxes, wall seconds, found, bound) after 1, 2, 4, 8, ... boxes and at the
            end (each bound certified at its time; not in :meth:`to_dict`).
    """

    sense: str
    found: float
    bound: float
    argbest: Array
    gap: float
    boxes: int
    open_boxes: int
    converged: bool
    wall_time_s: float
    leaves: tuple[tuple[Array, Array, float], ...] = field(default=(), repr=False, compare=False)
    operations: tuple[OperationUse, ...] = field(default=(), repr=False, compare=False)
    trace: tuple[tuple[int, float, float, float], ...] = field(default=(), repr=False, compare=False)

    @property
    def assumptions(self) -> str:
        """The operations met and how each was enclosed, in one sentence."""
        return describe_operations(self.operations)

    def to_dict(self) -> dict[str, Any]:
        return {
            "sense": self.sense,
            "found": self.found,
            "bound": self.bound,
            "argbest": self.argbest.tolist(),
            "gap": self.gap,
            "boxes": self.boxes,
            "open_boxes": self.open_boxes,
            "converged": self.converged,
            "wall_time_s": self.wall_time_s,
            "operations": [u.to_dict() for u in self.operations],
            "assumptions": self.assumptions,
        }


MAX_BOXES = 5_000_000
"""The largest box budget a search takes: at 0.2 to 6 ms a box that is 20 minutes to 8 hours, and the open
boxes of a long search take memory in proportion."""


def box_budget(value: Any, name: str = "max_boxes") -> int:
    """A box budget checked: an integer from 1 to :data:`MAX_BOXES` (a typed error naming ``name`` otherwise)."""
    return integer(name, value, minimum=1, maximum=MAX_BOXES, why="MAX_BOXES: hours of work, and memory")


def _scalar(f: ca.Function | IntervalFunction, index: int) -> tuple[IntervalFunction, int]:
    F = f if isinstance(f, IntervalFunction) else IntervalFunction(f)
    integer("index", index)
    if F.f.n_in() != 1:
        raise OptionError("function", F.f.name(), "must take one input vector (stack the inputs, or fix the others)")
    n_out = F.f.nnz_out(0)
    if not 0 <= index < n_out:
        raise OptionError("index", index, f"must name one of the first output's {n_out} entries")
    return F, index


def _relgap(found: float, bound: float) -> float:
    return abs(bound - found) / max(abs(found), abs(bound), 1e-300)


def side_smear(e: Any, lo: Array, hi: Array, rows: Any = slice(None)) -> Callable[[], Array | None]:
    """Each side's smear over the box [lo, hi] (:mod:`assc_verify.certify.bnb`), computed when asked for (only a
    box that is split needs it): the largest over ``rows`` of |df_r/dx_i| (the enclosure ``e``'s
    :attr:`~assc_verify.certify.interval.Enclosure.slopes`) times the side's width; None without slopes (a
    smear that is not finite or all zero is not used either: :func:`branch_and_bound`)."""

    def smear() -> Array | None:
        slopes = e.slopes
        return None if slopes is None else np.atleast_2d(np.asarray(slopes)[rows]).max(axis=0) * (hi - lo)

    return smear


def branch_and_bound(
    box_bound: Callable[[Array, Array], float | tuple[float, Array | None] | tuple[float, Array | None, Any]],
    point_value: Callable[[Array], float],
    lower: Any,
    upper: Any,
    *,
    rtol: float = 0.01,
    atol: float = 0.0,
    max_boxes: int = 20_000,
    progress: bool = False,
    sense: str = "max",
    label: str = "",
    split_scale: Any = None,
    keep_leaves: bool = False,
    decide: float | None = None,
    functions: Sequence[IntervalFunction] = (),
) -> BoundResult:
    """The best-first search of the module docstring, for any certified box bound.

    Args:
        box_bound: (lower, upper) of a box -> a certified upper bound (``sense="max"``) or lower bound
            (``"min"``) of the quantity over the box; or (that bound, a point of the box worth evaluating or
            None), for a bound that knows where the quantity is likely largest (the box's midpoint is evaluated
            too); or (that bound, the point or None, each side's smear, a function returning it, or None), so
            that the box is split along the side of the largest smear rather than the widest (:func:`side_smear`;
            a heuristic: any choice of side leaves the bound sound).
        point_value: a point -> the quantity's value there (``found`` is the best of them).
        lower, upper: the box's corners.
        rtol, atol, max_boxes, progress: as :func:`maximise`.
        sense: ``"max"`` or ``"min"``.
        label: the progress bar's name.
        split_scale: the unit of each side for the choice of the side to split (default the initial box's
            sides): a box is split along the side widest in these units, so a smaller unit splits that side
            sooner.
        keep_leaves: keep the final paving (:attr:`BoundResult.leaves`).
        decide: stop once the supremum (infimum) is known to lie on one side of this value: the bound below it
            or a found value above it (the other way round for ``min``); ``converged`` is then True.
        functions: the interval functions ``box_bound`` encloses, whose operations the result lists as its
            assumptions (:attr:`BoundResult.operations`).

    Raises:
        OptionError: a bad box, tolerance, budget, sense, split scale or threshold.
    """
    if sense not in ("max", "min"):
        raise OptionError("sense", sense, "must be 'max' or 'min'")
    if not callable(box_bound) or not callable(point_value):
        bad = "box_bound" if not callable(box_bound) else "point_value"
        raise ArgumentTypeError(bad, box_bound if bad == "box_bound" else point_value, "a function")
    max_boxes = box_budget(max_boxes)
    rtol, atol = real_number("rtol", rtol), real_number("atol", atol)
    lo0 = np.atleast_1d(np.asarray(lower, dtype=float))
    hi0 = np.atleast_1d(np.asarray(upper, dtype=float))
    if lo0.shape != hi0.shape or lo0.ndim != 1 or not np.all(np.isfinite(lo0)) or not np.all(np.isfinite(hi0)):
        raise OptionError("box", (lower, upper), "needs finite lower and upper bounds of one shape")
    if np.any(lo0 > hi0):
        raise OptionError("box", (lower, upper), "needs lower <= upper on every side")
    if not (0 < rtol < 1) and atol <= 0:
        raise OptionError("rtol", rtol, "must be in (0, 1) (or give atol > 0)")
    if decide is not None and not np.isfinite(decide):
        raise OptionError("decide", decide, "must be a finite number (or None)")
    n = lo0.size
    sign = 1.0 if sense == "max" else -1.0
    threshold = None if decide is None else sign * float(decide)
    scale = np.where(hi0 > lo0, hi0 - lo0, 1.0)
    if split_scale is not None:
        scale = np.atleast_1d(np.asarray(split_scale, dtype=float))
        if scale.shape != lo0.shape or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise OptionError("split_scale", split_scale, f"needs {lo0.size} finite positive units, one per side")
    bar = None
    if progress:
        import sys

        from tqdm import tqdm

        bar = tqdm(total=max_boxes, file=sys.stderr, desc=label or f"branch and bound ({sense})", unit="box")
    t0 = time.perf_counter()
    since = [dict(F.withheld) for F in functions]
    mid = 0.5 * (lo0 + hi0)
    best, arg = sign * point_value(mid), mid

    def bound_of(a: Array, b: Array) -> tuple[float, Any]:
        nonlocal best, arg
        got, smear = box_bound(a, b), None
        if isinstance(got, tuple):
            got, x, *rest = got
            if x is not None:
                v = sign * point_value(x)
                if v > best:
                    best, arg = v, x
            smear = rest[0] if rest else None
        return sign * float(got), smear

    def side(lo: Array, hi: Array, smear: Any) -> int:
        s = smear() if callable(smear) else smear
        s = None if s is None else np.asarray(s, dtype=float)
        if s is not None and s.shape == lo.shape and np.all(np.isfinite(s)) and s.max() > 0:
            return int(np.argmax(s))
        return int(np.argmax((hi - lo) / scale))

    first, smear0 = bound_of(lo0, hi0)
    heap: list[tuple[float, int, Array, Array, Any]] = [(-first, 0, lo0, hi0, smear0)]
    boxes, counter = 1, 1
    converged = False
    dropped: list[tuple[Array, Array, float]] = []
    trace: list[tuple[int, float, float, float]] = []
    mark = 1
    while heap:
        top = -heap[0][0]
        if boxes >= mark:  # the bracket now: every box not in the heap is below ``best``
            trace.append((boxes, time.perf_counter() - t0, sign * best, sign * max(top, best)))
            mark *= 2
            if bar is not None:
                lo_b, hi_b = sorted((sign * best, sign * max(top, best)))
                bar.set_postfix_str(f"[{lo_b:.5g}, {hi_b:.5g}]", refresh=False)
        if top - best <= atol or _relgap(best, top) <= rtol:
            converged = True
            break
        if threshold is not None and (top < threshold or best > threshold):
            converged = True
            break
        if boxes >= max_boxes:
            break
        neg_parent, _, lo, hi, smear = heapq.heappop(heap)
        j = side(lo, hi, smear)
        cut = 0.5 * (lo[j] + hi[j])
        on = np.arange(n) == j
        for a, b in ((lo, np.where(on, cut, hi)), (np.where(on, cut, lo), hi)):
            m = 0.5 * (a + b)
            v = sign * point_value(m)
            if v > best:
                best, arg = v, m
            ub, sm = bound_of(a, b)
            ub = min(ub, -neg_parent)  # the parent's bound holds on its half too (a form need not be isotone)
            boxes += 1
            if bar is not None:
                bar.update(1)
            if ub > best:
                heapq.heappush(heap, (-ub, counter, a, b, sm))
                counter += 1
            elif keep_leaves:
                dropped.append((a, b, sign * ub))
        if not heap:
            converged = True
    if bar is not None:
        bar.close()
    top = max(-heap[0][0] if heap else best, best)
    leaves = tuple(dropped) + tuple((a, b, -sign * nb) for nb, _, a, b, _ in heap) if keep_leaves else ()
    wall = time.perf_counter() - t0
    trace.append((boxes, wall, sign * best, sign * top))
    return BoundResult(
        sense, sign * best, sign * top, np.asarray(arg), _relgap(best, top), boxes, len(heap), converged,
        wall, leaves, operations_used(functions, since), tuple(trace),
    )  # fmt: skip


def maximise(
    f: ca.Function | IntervalFunction,
    lower: Any,
    upper: Any,
    *,
    index: int = 0,
    rtol: float = 0.01,
    atol: float = 0.0,
    max_boxes: int = 20_000,
    progress: bool = False,
    sense: str = "max",
    outside: Sequence[tuple[int, float]] = (),
    decide: float | None = None,
    label: str = "",
    monotone: bool = True,
) -> BoundResult:
    """The supremum of entry ``index`` of ``f``'s first output over the box [lower, upper], bracketed.

    Args:
        f: an SX function of one input vector (or its :class:`IntervalFunction`).
        lower, upper: the box's corners, one value per input entry.
        rtol, atol: stop at this relative or absolute gap between ``found`` and ``bound``.
        max_boxes: stop after enclosing this many boxes.
        progress: a progress bar on stderr (boxes enclosed, and the bracket after 1, 2, 4, ... boxes).
        sense: ``"max"``, or ``"min"`` for the infimum (:func:`minimise`).
        outside: (entry k, radius r) pairs: the set searched is the part of the box where every entry k of the
            first output is >= r (outside a ball, for a norm).  A box on which an entry k is certainly below r is
            dropped; a point counts only where every entry k is certainly >= r.
        decide, label: as :func:`branch_and_bound` (the label defaults to the function's name).
        monotone: on a box where the entry is monotone in a side (its derivative's enclosure of one sign, from the
            mean-value form), the supremum over the box is the supremum over the face at the side's upper end
            (lower end for a decreasing entry; the other way round for ``min``): the box's bound is also taken on
            that face, whose midpoint is evaluated, and the side is not split.  With ``outside`` the set searched
            is a part of the box, whose supremum is at most the box's, so the face's bound still holds (the face
            need not meet the set; its point counts only where it does).  Only for a function without lifted
            operations (a sign may jump where the Jacobian sees no slope).

    Raises:
        OptionError: a function of several inputs, an index out of range, a bad box or tolerance.
    """
    F, index = _scalar(f, index)
    n = F.f.nnz_in(0)
    if np.atleast_1d(np.asarray(lower, dtype=float)).shape != (n,):
        raise OptionError("box", (lower, upper), f"needs {n} lower and upper bounds, one per input entry")
    for k, r in outside:
        _scalar(F, k)
        if not (real_number("outside", r) >= 0):
            raise OptionError("outside", r, "a radius must be a finite number >= 0")
    hi_side = sense == "max"
    none = -np.inf if hi_side else np.inf  # the bound of a box outside the set, the value of a point outside it

    def face(e: Any, lo: Array, hi: Array) -> tuple[Array, Array] | None:
        """The face of the box where the entry is largest (smallest for ``min``) along its monotone sides, or
        None where it is monotone in none (:func:`maximise`'s ``monotone``)."""
        # a lifted sign may jump where its Jacobian sees no slope; fmax, fmin and |.| are continuous, but only
        # a function without a lifted operation is reduced, the plainest case to argue
        if not monotone or e.jacobian is None or F.lifted is not None:
            return None
        a, b, moved = lo.copy(), hi.copy(), False
        for i in range(lo.size):
            if hi[i] <= lo[i]:
                continue
            d_lo, d_hi = bounds(e.jacobian[index][i])
            up = d_lo >= 0 if hi_side else d_hi <= 0  # the entry is largest (smallest) at the side's upper end
            down = d_hi <= 0 if hi_side else d_lo >= 0
            if up or down:
                a[i] = b[i] = hi[i] if up else lo[i]
                moved = True
        return (a, b) if moved else None

    def box_bound(lo: Array, hi: Array) -> tuple[float, Array | None, Any]:
        e = F.enclose([(lo, hi)])
        if any(e.upper[0][k] < r for k, r in outside):
            return none, None, None
        value = float(e.upper[0][index]) if hi_side else float(e.lower[0][index])
        smear = side_smear(e, lo, hi, index)
        on = face(e, lo, hi)
        if on is None:
            return value, None, smear
        a, b = on
        ef = F.enclose([(a, b)])
        at_face = float(ef.upper[0][index]) if hi_side else float(ef.lower[0][index])
        fixed = a == b
        fixed &= hi > lo

        def spread() -> Array | None:  # a fixed side is not split: the supremum is on its face
            s = smear()
            return None if s is None else np.where(fixed, 0.0, s)

        tight = min(value, at_face) if hi_side else max(value, at_face)
        return tight, 0.5 * (a + b), spread

    def point_value(x: Array) -> float:
        (out,) = F.program.run([[arb(float(v)) for v in x]])
        if any(bounds(out[k])[0] < r for k, r in outside):
            return none
        lo, hi = bounds(out[index])
        return lo if hi_side else hi  # certified: the function is at least lo (max) or at most hi (min) at x

    return branch_and_bound(
        box_bound, point_value, lower, upper, rtol=rtol, atol=atol, max_boxes=max_boxes, progress=progress,
        sense=sense, label=label or f"{F.f.name()} ({sense})", decide=decide, functions=[F],
    )  # fmt: skip


def minimise(f: ca.Function | IntervalFunction, lower: Any, upper: Any, **kw: Any) -> BoundResult:
    """The infimum, bracketed: ``found`` (attained, a certified upper bound of the infimum) and ``bound`` (no point
    goes below it); see :func:`maximise`."""
    return maximise(f, lower, upper, sense="min", **kw)
