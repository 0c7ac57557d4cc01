"""Affine arithmetic over an SX function's instruction list (:class:`~assc_verify.certify.program.Program`): the
third enclosure of :class:`~assc_verify.certify.interval.IntervalFunction`, beside the natural and mean-value
forms.

Why this form.  The library's rigid-body expressions (M, C and G by a recursive Newton-Euler pass over a chain of
rotations) lose most of their width to the dependency problem: one joint angle enters hundreds of instructions,
and the natural form treats each occurrence as independent.  The mean-value form recovers the first order at the
box's centre, but its Jacobian is itself enclosed in the natural form, so on a six-joint arm it stays several times
too wide (the UR5's ||G||^2 over boxes of 0.1 rad: five times the sampled range).  An affine form carries the
dependency through every instruction instead::

    x = c + a_1 e_1 + ... + a_n e_n + [-E, E],      e_i in [-1, 1],

one noise symbol per entry of the stacked inputs (the box is x_i = m_i + r_i e_i), so that a sum of products of
sines of one angle keeps its cancellations exactly to first order, and only second-order terms go to the error E
(reduced affine arithmetic: one error term per form, so each instruction costs O(n)).  A Taylor model of order 2
would also keep the second order, at O(n^2) per instruction and with a polynomial range bound of its own; on the
library's arms the affine form takes the UR5's enclosures of M's entries (the recursive Newton-Euler ones) from
1.8 to 1.3 times their sampled range over boxes of 0.1 rad, and of ||G||^2 from 7.7 to 1.7 times
(``tests/test_affine.py`` measures the narrowing).  Over wide boxes its linearisation error grows with the square
of the width and the natural form is the narrower, so each instruction's natural enclosure is carried beside.

Rules (each sound for every point the operands' forms stand for; coefficients are arb balls, so each rule is
ball arithmetic and holds whatever the rounding; python-flint is the rounding layer):

* ``+``, ``-``, negation, doubling, constants: exact on the coefficients.
* ``x * y``: c_x c_y + sum a_i b_i / 2 at the centre, the linear terms c_x b + c_y a, and the error
  |c_x| E_y + |c_y| E_x + A_x E_y + A_y E_x + E_x E_y + A_x A_y - sum |a_i| |b_i| + sum |a_i b_i| / 2 (A = sum
  |a_i|; the products a_i b_i e_i^2 of one symbol range over [0, a_i b_i], so half goes to the centre); a square
  likewise, x^2 >= 0 left to the natural form.
* a smooth f of one argument (sin, cos, exp, log, sqrt, 1/x, tanh, atan): Taylor's theorem at the exact point
  x_0 = mid(c), f(x) = f(x_0) + f'(x_0) (x - x_0) + f''(xi) (x - x_0)^2 / 2, xi in X, the hull of x_0 and every
  value x takes (the form's range cut to the argument's natural enclosure), R = max |X - x_0|: the linear terms
  f'(x_0) a, and the error |f'(x_0)| (rad(c) + E) + sup |f''(X)| R^2 / 2.  Where f or f'' is not finite on X (a
  pole, the edge of a domain), the natural rule below instead.
* ``x / y``: x * (1 / y).
* every other operation (the guarded, lifted and non-smooth ones among them): its natural rule
  (:data:`~assc_verify.certify.operations.RULES`) on the operands' ranges, as a new form with no linear terms.
  Sound for any operation the natural form encloses, and it drops only the dependency.

A form whose error is not finite bounds nothing: its output's affine enclosure is left out of the intersection.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np
from flint import arb

from assc_verify.certify.operations import RULES, _sq, bounds

Form = tuple[arb, dict[int, arb], arb, arb]
"""(c, {i: a_i}, E, A): the set c + sum a_i e_i + [-E, E] over e in [-1, 1]^n (c and a_i balls, E >= 0), with
A >= sum |a_i|.  Only the symbols a form depends on are kept (a sine of one angle has one), so an instruction
costs the size of its operands' supports, not n."""

_UNIT = arb(0, 1)
_ZERO = arb(0)
_INF = arb("inf")


def _form(c: arb, a: dict[int, arb], e: arb) -> Form:
    return (c, a, e, sum((x.abs_upper() for x in a.values()), _ZERO))


def range_of(x: Form) -> arb:
    """A ball that holds every value of the form."""
    c, _, e, A = x
    return c + (A + e) * _UNIT


def _constant(value: arb) -> Form:
    """The form of a ball: its exact midpoint and its radius as the error."""
    if not value.is_finite():
        return (_ZERO, {}, _INF, _ZERO)
    return (arb(value.mid()), {}, value.rad(), _ZERO)


def _mul(x: Form, y: Form) -> Form:
    (cx, ax, ex, Ax), (cy, ay, ey, Ay) = x, y
    common = ax.keys() & ay.keys()
    same = sum((ax[k].abs_upper() * ay[k].abs_upper() for k in common), _ZERO)
    prods = [ax[k] * ay[k] for k in common]
    half = sum((p.abs_upper() for p in prods), _ZERO) / 2
    c = cx * cy + sum(prods, _ZERO) / 2
    a = {k: cy * v for k, v in ax.items()}
    for k, v in ay.items():
        a[k] = a[k] + cx * v if k in a else cx * v
    e = cx.abs_upper() * ey + cy.abs_upper() * ex + Ax * ey + Ay * ex + ex * ey + Ax * Ay - same + half
    return _form(c, a, e)


def _square(x: Form) -> Form:
    cx, ax, ex, A = x
    squares = [p * p for p in ax.values()]
    mags = sum((p.abs_upper() * p.abs_upper() for p in ax.values()), _ZERO)
    half = sum((s.abs_upper() for s in squares), _ZERO) / 2
    c = cx * cx + sum(squares, _ZERO) / 2
    e = 2 * cx.abs_upper() * ex + 2 * A * ex + ex * ex + A * A - mags + half
    return _form(c, {k: 2 * cx * p for k, p in ax.items()}, e)


def _add(x: Form, y: Form, sign: int) -> Form:
    (cx, ax, ex, _), (cy, ay, ey, _) = x, y
    a = dict(ax)
    for k, v in ay.items():
        a[k] = (a[k] + v if sign > 0 else a[k] - v) if k in a else (v if sign > 0 else -v)
    return _form(cx + cy if sign > 0 else cx - cy, a, ex + ey)


def _inv(x: arb) -> arb:
    return 1 / x


# f, f', f'' on balls; f'' is taken over the whole range of the argument
SMOOTH: dict[int, tuple[Callable[[arb], arb], Callable[[arb], arb], Callable[[arb], arb]]] = {
    ca.OP_SIN: (lambda x: x.sin(), lambda x: x.cos(), lambda x: -x.sin()),
    ca.OP_COS: (lambda x: x.cos(), lambda x: -x.sin(), lambda x: -x.cos()),
    ca.OP_EXP: (lambda x: x.exp(), lambda x: x.exp(), lambda x: x.exp()),
    ca.OP_LOG: (lambda x: x.log(), _inv, lambda x: -1 / (x * x)),
    ca.OP_SQRT: (lambda x: x.sqrt(), lambda x: 1 / (2 * x.sqrt()), lambda x: -1 / (4 * x * x.sqrt())),
    ca.OP_INV: (_inv, lambda x: -1 / (x * x), lambda x: 2 / (x * x * x)),
    ca.OP_TANH: (lambda x: x.tanh(), lambda x: 1 - x.tanh() ** 2, lambda x: -2 * x.tanh() * (1 - x.tanh() ** 2)),
    ca.OP_ATAN: (lambda x: x.atan(), lambda x: 1 / (1 + x * x), lambda x: -2 * x / ((1 + x * x) * (1 + x * x))),
}
"""The operations with a Taylor rule: (f, f', f'')."""


def _square_range(a: arb) -> arb:
    """x^2 over the ball a from its ends (the ball product a * a of a wide ball reaches below 0).  Only for the
    natural enclosures carried beside the forms: the natural form's own square (``operations._sq``) keeps the
    ball product, since moving it to the ends moves the paper's certified numbers (its branch and bounds then
    stop at other boxes, some a little looser: m_min 0.0024932 -> 0.0024928 kg m^2)."""
    lo, hi = bounds(a)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return _sq(a)
    ends = (arb(lo) * arb(lo), arb(hi) * arb(hi))
    return ends[0].union(ends[1]) if lo >= 0 or hi <= 0 else arb(0).union(ends[0]).union(ends[1])


def _narrowed(x: Form, natural: arb) -> arb:
    """The values of the form that its natural enclosure allows: both hold every value, so their intersection
    does."""
    r = range_of(x)
    return r.intersection(natural) if r.is_finite() and r.overlaps(natural) else natural


def _smooth(op: int, x: Form, natural: arb) -> Form | None:
    """Taylor's rule for ``op`` at the midpoint x0 of x's centre, over the segment from x0 to every value x may
    take (the form's range cut to its natural enclosure ``natural``); None where f'' or f is not finite there (a
    pole, the edge of a domain)."""
    f, d1, d2 = SMOOTH[op]
    c, a, e, _ = x
    x0 = arb(c.mid())
    X = _narrowed(x, natural).union(x0)  # every x and x0, so every point between
    if not X.is_finite():
        return None
    R = (X - x0).abs_upper()  # |x - x0| <= R
    h = d2(X)
    f0, g = f(x0), d1(x0)
    # f on the whole range too: f'' of log is finite left of 0, where log is not defined
    if not (h.is_finite() and f(X).is_finite() and f0.is_finite() and g.is_finite()):
        return None
    return _form(f0, {k: g * p for k, p in a.items()}, g.abs_upper() * (c.rad() + e) + h.abs_upper() * R * R / 2)


def _natural(op: int, args: Sequence[Form], naturals: Sequence[arb]) -> Form:
    """The operation's natural rule on the operands' values (:func:`_narrowed`), as a form with no linear
    terms."""
    return _constant(_rule(op)(*[_narrowed(x, v) for x, v in zip(args, naturals, strict=True)]))


def _rule(op: int) -> Callable[..., arb]:
    fn = RULES[op].fn
    assert fn is not None  # every operation an SX instruction list runs has one (Program refuses the others)
    return fn


def run_affine(
    program: Any, mids: Sequence[float] | np.ndarray, radius: Sequence[float] | np.ndarray
) -> list[list[arb]]:
    """The affine enclosure of ``program``'s outputs (balls per output nonzero) over the box of the stacked inputs
    ``mids +- radius`` (doubles; input entry i is mids_i + radius_i e_i, so each radius must be rounded up to cover
    the box, as :class:`~assc_verify.certify.interval.MeanValue`'s is).  A ball that is not finite bounds nothing
    (module docstring).  Each instruction's natural enclosure is carried beside its form: it bounds the range
    over which a Taylor rule's f'' is taken, and the operands of an operation without an affine rule."""
    offsets = np.concatenate([[0], np.cumsum(program.in_sizes)]).astype(int)
    w: list[Any] = [None] * program.work
    v: list[Any] = [None] * program.work  # the natural enclosures
    out: list[list[arb]] = [[_ZERO] * k for k in program.out_sizes]
    for op, o, i, const in program.steps:
        if op == ca.OP_CONST:
            w[o[0]], v[o[0]] = (arb(const), {}, _ZERO, _ZERO), arb(const)
            continue
        if op == ca.OP_INPUT:
            k = int(offsets[i[0]] + i[1])
            r = arb(float(radius[k]))
            w[o[0]] = (arb(float(mids[k])), {k: r} if radius[k] > 0 else {}, _ZERO, r)
            v[o[0]] = range_of(w[o[0]])
            continue
        if op == ca.OP_OUTPUT:
            out[o[0]][o[1]] = range_of(w[i[0]])
            continue
        square = op == ca.OP_SQ or (op == ca.OP_MUL and i[0] == i[1])
        args = i[: RULES[op].arity]
        nat = _square_range(v[i[0]]) if square else _rule(op)(*[v[x] for x in args])
        if op in (ca.OP_ADD, ca.OP_SUB):
            form = _add(w[i[0]], w[i[1]], 1 if op == ca.OP_ADD else -1)
        elif op == ca.OP_NEG:
            cx, ax, ex, A = w[i[0]]
            form = (-cx, {k: -p for k, p in ax.items()}, ex, A)
        elif op == ca.OP_TWICE:
            cx, ax, ex, A = w[i[0]]
            form = (2 * cx, {k: 2 * p for k, p in ax.items()}, 2 * ex, 2 * A)
        elif square:
            form = _square(w[i[0]])
        elif op == ca.OP_MUL:
            form = _mul(w[i[0]], w[i[1]])
        elif op == ca.OP_DIV:
            t = _smooth(ca.OP_INV, w[i[1]], v[i[1]])
            form = _natural(op, [w[x] for x in args], [v[x] for x in args]) if t is None else _mul(w[i[0]], t)
        elif op in SMOOTH:
            t = _smooth(op, w[i[0]], v[i[0]])
            form = _natural(op, [w[i[0]]], [v[i[0]]]) if t is None else t
        else:
            form = _natural(op, [w[x] for x in args], [v[x] for x in args])
        w[o[0]], v[o[0]] = form, nat
    return out
