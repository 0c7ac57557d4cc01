"""A certified upper bound of the Euclidean norm of a vector function over a box, and its branch and bound.

Over a box X with midpoint m and half-widths r, the mean-value form (:class:`~assc_verify.certify.interval.
MeanValue`) says f(x) = a + J (x - m) with a in one of the enclosed centres and J in the enclosed Jacobian.
Write a = a_c + da and J = J_c + dJ with |da| <= rad(a), |dJ| <= R entry by entry; then

    ||f(x)|| <= ||a_c + J_c (x - m)|| + ||rad(a)|| + ||R r||.

The first term is a convex function of x, so its largest value over the box is at a vertex: it is computed at
all 2^k vertices of the k sides that have a width (k <= :data:`MAX_VERTEX_SIDES`), in double precision with the
standard bound on the rounding of a dot product and of a norm (Higham, *Accuracy and Stability of Numerical
Algorithms*, 2nd ed., eqs. (3.5) and (3.12): gamma_k = k u / (1 - k u)) added, so the bound holds for the real
numbers.  It is intersected with the natural enclosure's ||max(|lower|, |upper|)||.  Where the largest value
is at a vertex of a small box, this bound is sharp to second order in the box's size, which a norm of the
componentwise interval enclosures is not (each component's extreme is at a different corner).

Why here and not a library: the bound needs the Jacobian enclosure of the library's own lifted expressions
(:mod:`assc_verify.certify.interval`); no interval package takes a CasADi function.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify.certify.bnb import BoundResult, branch_and_bound
from assc_verify.certify.interval import IntervalFunction
from assc_verify.certify.linalg import certified_sigma_max
from assc_verify.certify.operations import bounds, nonneg_sqrt
from assc_verify.errors import OptionError

Array = NDArray[np.float64]

MAX_VERTEX_SIDES = 12
"""Most sides with a width whose vertices are enumerated (4,096); a wider box gets the natural bound only."""

_U = np.finfo(float).eps / 2


def _gamma(k: int) -> float:
    return k * _U / (1 - k * _U)


def _up(x: float) -> float:
    """x rounded up by two units in the last place (for a sum of a few nonnegative doubles)."""
    return math.nextafter(math.nextafter(x, math.inf), math.inf)


def _norm_up(v: Array) -> float:
    """An upper bound of the real Euclidean norm of the nonnegative double vector v."""
    return _up(float(np.sqrt(np.sum(v * v))) * (1 + _gamma(v.size + 2)))


def _remainder(R: Array, r: Array) -> float:
    """An upper bound of ||dJ (x - m)|| over |dJ| <= R and |x - m| <= r (entry by entry): ||R r||."""
    return _norm_up(R @ r * (1 + _gamma(r.size + 1)))


def norm_box_bound(
    F: IntervalFunction, lo: Array, hi: Array, shape: tuple[int, int] | None = None
) -> tuple[float, Array]:
    """(a certified upper bound of ||f|| over the box [lo, hi], the point of the box where the bound's linear part
    is largest) for a function of one input vector (module docstring).

    ``shape``: read the first output (column-major) as a matrix of this shape and bound its spectral norm
    instead; each vertex's largest singular value is then certified (:func:`~assc_verify.certify.linalg.
    certified_sigma_max`), the other terms are the same, since the Frobenius norm bounds the spectral one.
    """
    box = [(lo, hi)]
    k_out = F.program.out_sizes[0]
    natural_pass = F.natural_pass(box)
    nat = natural_pass.outputs[0]
    extent = np.array([max(abs(a), abs(b)) for a, b in (bounds(v) for v in nat)])
    natural = _norm_up(extent) if np.all(np.isfinite(extent)) else math.inf
    mid = 0.5 * (lo + hi)
    mv = F.mean_value(box, natural_pass)
    sides = np.flatnonzero(hi > lo)
    if mv is None or sides.size > MAX_VERTEX_SIDES:
        return natural, mid
    jb = np.array([[bounds(v) for v in row] for row in mv.jacobian[:k_out]])  # (outputs, inputs, 2)
    if not np.all(np.isfinite(jb)):
        return natural, mid
    Jc = 0.5 * (jb[..., 0] + jb[..., 1])
    R = np.maximum(jb[..., 1] - Jc, Jc - jb[..., 0])
    R = np.nextafter(np.nextafter(R, np.inf), np.inf)
    r = mv.radius
    spread = _remainder(R, r)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=sides.size)))
    D = np.zeros((signs.shape[0], r.size))
    D[:, sides] = signs * r[sides]
    cb = np.array([[bounds(v) for v in centre[:k_out]] for centre in mv.centres])  # (cases, outputs, 2)
    if not np.all(np.isfinite(cb)):
        return natural, mid
    ac = 0.5 * (cb[..., 0] + cb[..., 1])
    arad = np.maximum(cb[..., 1] - ac, ac - cb[..., 0])
    arad = np.array([_up(_norm_up(v)) for v in arad])  # (cases,)
    lin = D @ Jc.T  # (vertices, outputs)
    Y = ac[:, None, :] + lin[None]
    err = _gamma(r.size + 1) * (np.abs(ac)[:, None, :] + (np.abs(D) @ np.abs(Jc).T)[None])
    if shape is None:
        ub = np.sqrt(np.sum(Y * Y, axis=2)) * (1 + _gamma(k_out + 6))
    else:
        rows, cols = shape
        ub = np.array([[certified_sigma_max(y.reshape(rows, cols, order="F")) for y in case] for case in Y])
    ub = (ub + np.sqrt(np.sum(err * err, axis=2)) * (1 + _gamma(k_out + 6))) * (1 + 4 * _U) + arad[:, None]
    case, k = np.unravel_index(int(np.argmax(ub)), ub.shape)
    best = _up(_up(float(ub[case, k])) + spread)
    arg = np.clip(mv.mids + D[k], lo, hi)
    return min(natural, _up(best)), arg


def maximise_norm(
    f: ca.Function | IntervalFunction,
    lower: Any,
    upper: Any,
    *,
    rtol: float = 0.01,
    max_boxes: int = 20_000,
    progress: bool = False,
    label: str = "",
    split_scale: Any = None,
    atol: float = 0.0,
    keep_leaves: bool = False,
    shape: tuple[int, int] | None = None,
) -> BoundResult:
    """The supremum of ||f(x)||_2 over the box [lower, upper], bracketed: ``found`` (attained at ``argbest``, a
    certified lower bound) and ``bound`` (certified: no point of the box exceeds it).

    Args:
        f: an SX function of one input vector (or its :class:`IntervalFunction`); its first output is the vector.
        lower, upper: the box's corners.
        rtol, atol, max_boxes, progress, split_scale, keep_leaves: as
            :func:`~assc_verify.certify.bnb.branch_and_bound`.
        shape: the first output is a matrix of this shape (column-major): bound its spectral norm.
        label: the progress bar's name.

    Raises:
        OptionError: a function of several inputs, a bad box or tolerance.
    """
    F = f if isinstance(f, IntervalFunction) else IntervalFunction(f)
    if F.f.n_in() != 1:
        raise OptionError("function", F.f.name(), "must take one input vector (stack the inputs, or fix the others)")
    n = F.f.nnz_in(0)
    if np.atleast_1d(np.asarray(lower, dtype=float)).shape != (n,):
        raise OptionError("box", (lower, upper), f"needs {n} lower and upper bounds, one per input entry")
    k_out = F.program.out_sizes[0]

    if shape is not None and shape[0] * shape[1] != k_out:
        raise OptionError("shape", shape, f"must hold the first output's {k_out} entries")

    def point_value(x: Array) -> float:
        (out,) = F.program.run([[arb(float(v)) for v in x]])
        if shape is not None:  # the largest singular value at a point, from below: ||A v|| for A's top v
            A = np.array([float(v.mid()) for v in out[:k_out]]).reshape(shape, order="F")
            _, _, vt = np.linalg.svd(A)
            v = vt[0]
            rows = [
                sum((out[r + shape[0] * c] * arb(float(v[c])) for c in range(shape[1])), arb(0))
                for r in range(shape[0])
            ]
            num = nonneg_sqrt(sum((y * y for y in rows), arb(0)))
            den = nonneg_sqrt(sum((arb(float(w)) * arb(float(w)) for w in v), arb(0)))
            return bounds(num / den)[0]
        norm = nonneg_sqrt(sum((v * v for v in out[:k_out]), arb(0)))
        return bounds(norm)[0]  # certified: ||f(x)|| is at least this

    return branch_and_bound(
        lambda a, b: norm_box_bound(F, a, b, shape), point_value, lower, upper, rtol=rtol, max_boxes=max_boxes,
        progress=progress, label=label or f"||{F.f.name()}||", split_scale=split_scale, atol=atol,
        keep_leaves=keep_leaves, functions=[F],
    )  # fmt: skip
