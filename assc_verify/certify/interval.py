"""Sound interval enclosures of the library's own CasADi expressions over a box.

Every quantity the stability argument needs (M, C, G, psi, eps = psi - W^T h, dL/dt along the closed loop, a
robot's rigid-body terms) is a CasADi SX function.  :class:`IntervalFunction` evaluates such a function over a
box of its inputs and returns, for every output entry, an interval that contains the entry's value at *every*
point of the box: each operation is evaluated on arb balls (python-flint, the Arb library: midpoint-radius
intervals whose every operation rounds outward, so the enclosure holds for the real numbers, not only for
doubles).  Two forms:

* **natural**: the instruction list evaluated operation by operation on intervals; its width shrinks in
  proportion to the box's (first order);
* **centred** (mean-value form): f(m) + J(box) (box - m), with J CasADi's own Jacobian of the function, also
  evaluated on intervals; its width shrinks with the square of the box's once the box is small (second
  order).  It holds for functions differentiable on the box; where the function has a non-smooth operation
  (abs, sign, fmin, fmax, floor, a branch) only the natural form is used.  :meth:`IntervalFunction.enclose`
  intersects the two (both hold, so their intersection does).

Why an interpreter written here: CasADi has no interval arithmetic, and the interval libraries on the package
index (python-flint's arb, Codac's IBEX intervals) take expressions of their own.  Walking the Function's
instruction list reaches every operation CasADi emits (among them atan2, fmin/fmax and if_else) with no second
copy of the expressions.  Arb rather than Codac: the library's functions are trigonometric and branchy scalar
code, which arb balls cover operation by operation with rigorous outward rounding, and its wheels are small;
Codac's strength (contractors on constraint networks) is not what the branch and bound here needs.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify.errors import OptionError

Array = NDArray[np.float64]

_UNARY_SMOOTH = {
    ca.OP_NEG: lambda a: -a,
    ca.OP_SIN: lambda a: a.sin(),
    ca.OP_COS: lambda a: a.cos(),
    ca.OP_TAN: lambda a: a.tan(),
    ca.OP_EXP: lambda a: a.exp(),
    ca.OP_LOG: lambda a: a.log(),
    ca.OP_SQRT: lambda a: a.sqrt(),
    ca.OP_TANH: lambda a: a.tanh(),
    ca.OP_SINH: lambda a: a.sinh(),
    ca.OP_COSH: lambda a: a.cosh(),
    ca.OP_ASIN: lambda a: a.asin(),
    ca.OP_ACOS: lambda a: a.acos(),
    ca.OP_ATAN: lambda a: a.atan(),
    ca.OP_INV: lambda a: 1 / a,
    ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_ASSIGN: lambda a: a,
}
_BINARY_SMOOTH = {
    ca.OP_ADD: lambda a, b: a + b,
    ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b,
    ca.OP_ATAN2: lambda a, b: arb.atan2(a, b),
}
NON_SMOOTH = frozenset(
    {
        ca.OP_FABS,
        ca.OP_SIGN,
        ca.OP_FMIN,
        ca.OP_FMAX,
        ca.OP_FLOOR,
        ca.OP_CEIL,
        ca.OP_IF_ELSE_ZERO,
        ca.OP_LT,
        ca.OP_LE,
        ca.OP_EQ,
        ca.OP_NE,
        ca.OP_NOT,
        ca.OP_AND,
        ca.OP_OR,
    }
)
"""Operations without a derivative everywhere: a function that has one gets the natural form only."""


def hull(lo: arb, hi: arb) -> arb:
    """The smallest ball containing both balls (for lo <= hi: the interval from lo's lower to hi's upper end)."""
    return lo.union(hi)


def interval(lo: float, hi: float) -> arb:
    """The ball containing [lo, hi] (exact doubles)."""
    if not (lo <= hi):
        raise OptionError("box", (lo, hi), "needs lower <= upper")
    return hull(arb(lo), arb(hi))


def bounds(a: arb) -> tuple[float, float]:
    """(lower, upper): doubles that enclose the ball, rounded outward by two units in the last place beyond
    Arb's own bounds (-inf, inf for a non-finite ball)."""
    if not a.is_finite():
        return -math.inf, math.inf
    lo_b, hi_b = a.lower(), a.upper()
    lo = float(lo_b.mid()) - float(lo_b.rad())
    hi = float(hi_b.mid()) + float(hi_b.rad())
    for _ in range(2):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
    return lo, hi


def _truth(a: arb) -> arb:
    """A condition's value as an interval: 0 where it is certainly false, 1 where certainly true, else [0, 1]."""
    if a.is_zero():
        return arb(0)
    if not a.contains(0):
        return arb(1)
    return interval(0.0, 1.0)


def _compare(a: arb, b: arb, op: int) -> arb:
    d = a - b
    lo, hi = bounds(d)
    if op == ca.OP_LT:
        certain, impossible = hi < 0, lo >= 0
    elif op == ca.OP_LE:
        certain, impossible = hi <= 0, lo > 0
    elif op == ca.OP_EQ:
        certain, impossible = lo == hi == 0, lo > 0 or hi < 0
    else:  # OP_NE
        certain, impossible = lo > 0 or hi < 0, lo == hi == 0
    return arb(1) if certain else arb(0) if impossible else interval(0.0, 1.0)


def _fmax(a: arb, b: arb) -> arb:
    (alo, ahi), (blo, bhi) = bounds(a), bounds(b)
    if ahi <= blo:
        return b
    if bhi <= alo:
        return a
    return interval(max(alo, blo), max(ahi, bhi))


def _fmin(a: arb, b: arb) -> arb:
    return -_fmax(-a, -b)


def _sq(a: arb) -> arb:
    lo, hi = bounds(a)
    if lo >= 0 or hi <= 0:
        return a * a
    u = arb(max(-lo, hi))
    return hull(arb(0), u * u)


def _abs(a: arb) -> arb:
    lo, hi = bounds(a)
    if lo >= 0:
        return a
    if hi <= 0:
        return -a
    return interval(0.0, max(-lo, hi))


def _sign(a: arb) -> arb:
    lo, hi = bounds(a)
    if lo > 0:
        return arb(1)
    if hi < 0:
        return arb(-1)
    return interval(-1.0 if lo < 0 else 0.0, 1.0 if hi > 0 else 0.0)


def _pow(a: arb, b: arb) -> arb:
    """a^b: repeated products for a small integer exponent (any sign of a), exp(b log a) otherwise (a > 0)."""
    blo, bhi = bounds(b)
    if b.is_exact() and float(b.mid()) == round(float(b.mid())) and abs(float(b.mid())) <= 64:
        n = int(round(float(b.mid())))
        if n == 0:
            return arb(1)
        base = a if n > 0 else 1 / a
        out, sq, k = arb(1), base, abs(n)
        first = True
        while k:
            if k & 1:
                out = sq if first else out * sq
                first = False
            k >>= 1
            if k:
                sq = _sq(sq)
        return out
    return (b * a.log()).exp()


def _if_else_zero(c: arb, x: arb) -> arb:
    t = _truth(c)
    if t.is_zero():
        return arb(0)
    if t.is_exact():  # certainly true
        return x
    return hull(_fmin(arb(0), x), _fmax(arb(0), x))


_UNARY_OTHER = {
    ca.OP_SQ: _sq,
    ca.OP_FABS: _abs,
    ca.OP_SIGN: _sign,
    ca.OP_FLOOR: lambda a: a.floor(),
    ca.OP_CEIL: lambda a: a.ceil(),
    ca.OP_NOT: lambda a: arb(1) - _truth(a),
}
_BINARY_OTHER = {
    ca.OP_FMAX: _fmax,
    ca.OP_FMIN: _fmin,
    ca.OP_POW: _pow,
    ca.OP_CONSTPOW: _pow,
    ca.OP_IF_ELSE_ZERO: _if_else_zero,
    ca.OP_AND: lambda a, b: _truth(a) * _truth(b),
    ca.OP_OR: lambda a, b: arb(1) - (arb(1) - _truth(a)) * (arb(1) - _truth(b)),
}
_BINARY_OTHER.update({op: functools.partial(_compare, op=op) for op in (ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE)})
UNARY = {**_UNARY_SMOOTH, **_UNARY_OTHER}
BINARY = {**_BINARY_SMOOTH, **_BINARY_OTHER}
SUPPORTED = frozenset(UNARY) | frozenset(BINARY) | {ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT}


@dataclass(frozen=True)
class Program:
    """An SX function's instruction list, read once: (op, outputs, inputs, constant) per instruction."""

    name: str
    n_in: int
    in_sizes: tuple[int, ...]
    out_sizes: tuple[int, ...]
    work: int
    steps: tuple[tuple[int, tuple[int, ...], tuple[int, ...], float], ...]
    smooth: bool

    @staticmethod
    def of(f: ca.Function) -> Program:
        if not f.is_a("SXFunction"):
            raise OptionError("function", f.name(), "must be an SX function (expand an MX function first)")
        steps = []
        smooth = True
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            if op not in SUPPORTED:
                raise OptionError("function", f.name(), f"uses CasADi operation {op}, which has no interval form here")
            smooth = smooth and op not in NON_SMOOTH
            const = f.instruction_constant(k) if op == ca.OP_CONST else 0.0
            steps.append((op, tuple(f.instruction_output(k)), tuple(f.instruction_input(k)), const))
        return Program(
            f.name(),
            f.n_in(),
            tuple(f.nnz_in(i) for i in range(f.n_in())),
            tuple(f.nnz_out(i) for i in range(f.n_out())),
            f.sz_w(),
            tuple(steps),
            smooth,
        )

    def run(self, inputs: Sequence[Sequence[arb]]) -> list[list[arb]]:
        """The outputs (nonzeros of each) for inputs given as balls (nonzeros of each input)."""
        w: list[Any] = [None] * self.work
        out: list[list[arb]] = [[arb(0)] * n for n in self.out_sizes]
        for op, o, i, c in self.steps:
            if op == ca.OP_CONST:
                w[o[0]] = arb(c)
            elif op == ca.OP_INPUT:
                w[o[0]] = inputs[i[0]][i[1]]
            elif op == ca.OP_OUTPUT:
                out[o[0]][o[1]] = w[i[0]]
            elif op in BINARY:
                w[o[0]] = BINARY[op](w[i[0]], w[i[1]])
            else:
                w[o[0]] = UNARY[op](w[i[0]])
        return out


@dataclass(frozen=True)
class Enclosure:
    """Enclosures of a function's outputs over a box.

    Attributes:
        lower, upper: per output, the bounds of each nonzero (column-major), doubles rounded outward.
        form: ``"natural"``, ``"centred"`` or ``"both"`` (their intersection).
    """

    lower: list[Array]
    upper: list[Array]
    form: str

    def width(self, k: int = 0) -> Array:
        return self.upper[k] - self.lower[k]


@dataclass
class IntervalFunction:
    """A CasADi SX function evaluated on intervals (:mod:`assc_verify.certify.interval`).

    Args:
        f: the function; inputs dense column vectors (or matrices, read by their nonzeros).
        centred: also build the mean-value form (its Jacobian is CasADi's, of the stacked outputs with respect to
            the stacked inputs); ignored for a function with a non-smooth operation.
    """

    f: ca.Function
    centred: bool = True
    program: Program = field(init=False)
    jacobian: Program | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.program = Program.of(self.f)
        if self.centred and self.program.smooth:
            x = [ca.SX.sym(f"x{i}", self.f.sparsity_in(i)) for i in range(self.f.n_in())]
            y = ca.vertcat(*[ca.vec(v) for v in self.f.call(x)])
            xs = ca.vertcat(*[ca.vec(v) for v in x])
            J = ca.jacobian(y, xs)
            self.jacobian = Program.of(ca.Function(f"{self.f.name()}_jac", x, [ca.densify(J)]))

    @property
    def smooth(self) -> bool:
        return self.program.smooth

    def _balls(self, box: Sequence[tuple[Array, Array]]) -> list[list[arb]]:
        if len(box) != self.program.n_in:
            raise OptionError("box", len(box), f"needs one (lower, upper) pair per input ({self.program.n_in})")
        out = []
        for i, (lo, hi) in enumerate(box):
            lo, hi = np.atleast_1d(np.asarray(lo, dtype=float)), np.atleast_1d(np.asarray(hi, dtype=float))
            if lo.shape != (self.program.in_sizes[i],) or hi.shape != lo.shape:
                raise OptionError("box", i, f"input {i} needs {self.program.in_sizes[i]} lower and upper bounds")
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
                raise OptionError("box", i, "bounds must be finite with lower <= upper")
            out.append([interval(float(a), float(b)) for a, b in zip(lo, hi, strict=True)])
        return out

    def natural(self, box: Sequence[tuple[Array, Array]]) -> list[list[arb]]:
        """The natural enclosure: balls per output nonzero."""
        return self.program.run(self._balls(box))

    def centred_form(self, box: Sequence[tuple[Array, Array]]) -> list[list[arb]] | None:
        """The mean-value enclosure f(m) + J(box) (box - m), or None for a non-smooth function."""
        if self.jacobian is None:
            return None
        balls = self._balls(box)
        mids = [[arb(float(b.mid())) for b in inp] for inp in balls]
        fm = self.program.run(mids)
        (J,) = self.jacobian.run(balls)
        dx = [b - m for inp, minp in zip(balls, mids, strict=True) for b, m in zip(inp, minp, strict=True)]
        n_out = sum(self.program.out_sizes)
        rows = len(dx)
        flat_f = [v for o in fm for v in o]
        res = []
        for r in range(n_out):
            acc = flat_f[r]
            for c in range(rows):
                acc = acc + J[c * n_out + r] * dx[c]  # J is dense, column-major
            res.append(acc)
        out, k = [], 0
        for n in self.program.out_sizes:
            out.append(res[k : k + n])
            k += n
        return out

    def enclose(self, box: Sequence[tuple[Array, Array]], form: str = "both") -> Enclosure:
        """Bounds of every output nonzero over ``box`` (a (lower, upper) pair per input).

        Args:
            form: ``"natural"``, ``"centred"`` (a smooth function only) or ``"both"`` (their intersection; the
                natural form alone for a non-smooth function).
        """
        if form not in ("natural", "centred", "both"):
            raise OptionError("form", form, "must be 'natural', 'centred' or 'both'")
        nat = self.natural(box) if form != "centred" else None
        cen = self.centred_form(box) if form != "natural" else None
        if form == "centred" and cen is None:
            raise OptionError("form", form, f"{self.f.name()} has a non-smooth operation; use the natural form")
        lows, ups = [], []
        for k, n in enumerate(self.program.out_sizes):
            lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
            for src in (nat, cen):
                if src is None:
                    continue
                b = np.array([bounds(v) for v in src[k]]).reshape(n, 2)
                lo, hi = np.maximum(lo, b[:, 0]), np.minimum(hi, b[:, 1])
            lows.append(lo)
            ups.append(hi)
        used = "both" if (nat is not None and cen is not None) else ("centred" if cen is not None else "natural")
        return Enclosure(lows, ups, used)
