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
  order).  :meth:`IntervalFunction.enclose` intersects the two (both hold, so their intersection does).

The mean-value form needs a function differentiable on the box.  The library's expressions have four
non-smooth operations that are handled by **lifting** (:class:`~assc_verify.certify.lifting.Lifted`): each
sign(a) is replaced by a selector sigma, each fmax(a, b) and fmin(a, b) by b + tau (a - b), each |a| by
rho a, so that the lifted function
g(x, selectors) is smooth in x for fixed selectors, and f(x) = g(x, selectors(x)).  On a box the natural pass
encloses every selector (sigma in {-1, 0, 1}, tau in [0, 1], rho in [-1, 1], or a single value where the
branch is decided on the whole box).  Then for every x of the box, f(x) = g(m, s) + J_x(xi, s)(x - m) with
s = selectors(x) (the mean-value theorem for g(., s)), so f(box) lies in the union over the enclosed selectors
of g(m, S) + J_x(box, S)(box - m).  The signs (discontinuous: their jump is not small with the box) are
enumerated over their possible values; tau and rho are carried as intervals.  A function with any other
non-smooth operation (floor, ceil, a comparison, a branch) gets the natural form only.

Why an interpreter written here: CasADi has no interval arithmetic, and the interval libraries on the package
index (python-flint's arb, Codac's IBEX intervals) take expressions of their own.  Walking the Function's
instruction list reaches every operation CasADi emits (among them atan2, fmin/fmax and if_else) with no second
copy of the expressions.  Arb rather than Codac: the library's functions are trigonometric and branchy scalar
code, which arb balls cover operation by operation with rigorous outward rounding, and its wheels are small;
Codac's strength (contractors on constraint networks) is not what the branch and bound here needs.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify.errors import OptionError

if TYPE_CHECKING:
    from assc_verify.certify.lifting import Lifted

Array = NDArray[np.float64]

_UNARY_SMOOTH = {
    ca.OP_NEG: lambda a: -a,
    ca.OP_SIN: lambda a: a.sin(),
    ca.OP_COS: lambda a: a.cos(),
    ca.OP_TAN: lambda a: a.tan(),
    ca.OP_EXP: lambda a: a.exp(),
    ca.OP_LOG: lambda a: a.log(),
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
"""Operations without a derivative everywhere."""
LIFTABLE = frozenset({ca.OP_SIGN, ca.OP_FMAX, ca.OP_FMIN, ca.OP_FABS})
"""The non-smooth operations the centred form lifts (module docstring); any other one leaves the natural form only."""
MAX_SIGN_CASES = 81
"""Most combinations of undecided signs enumerated on one box (four signs); past it they are carried as intervals."""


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


def nonneg_sqrt(a: arb) -> arb:
    """sqrt on its domain [0, inf) (the convention of interval standards, IEEE 1788): a ball that reaches below
    zero, as a sum of squares' enclosure does by its rounding, is cut at zero first."""
    lo, hi = bounds(a)
    if lo < 0 <= hi:
        return hull(arb(0), arb(hi).sqrt())  # sqrt is increasing: [0, sqrt(hi)]
    return a.sqrt()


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
    ca.OP_SQRT: nonneg_sqrt,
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


def _op_name(op: int) -> str:
    """CasADi's name of an operation code (``OP_CALL`` for 48: a call of another function, e.g. a lookup table)."""
    names = [k for k in dir(ca) if k.startswith("OP_") and getattr(ca, k) == op]
    return f"{names[0]} ({op})" if names else str(op)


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
    liftable: bool = False
    """Every non-smooth operation is one of :data:`LIFTABLE` (and there is at least one)."""

    @staticmethod
    def of(f: ca.Function) -> Program:
        if not f.is_a("SXFunction"):
            raise OptionError("function", f.name(), "must be an SX function (expand an MX function first)")
        steps = []
        smooth, liftable = True, True
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            if op not in SUPPORTED:
                raise OptionError(
                    "function", f.name(), f"uses CasADi operation {_op_name(op)}, which has no interval form here"
                )
            smooth = smooth and op not in NON_SMOOTH
            liftable = liftable and (op not in NON_SMOOTH or op in LIFTABLE)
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
            liftable and not smooth,
        )

    @functools.cached_property
    def _code(self) -> list[tuple[int, Any, int, int, int]]:
        """The instruction list as (kind, operation or constant, output, first input, second input): kinds 0 a
        constant (its ball made once), 1 an input, 2 an output, 3 a binary operation, 4 a unary one, 5 a lifted
        binary one, 6 a lifted unary one (both record their selector)."""
        code: list[tuple[int, Any, int, int, int]] = []
        for op, o, i, c in self.steps:
            if op == ca.OP_CONST:
                code.append((0, arb(c), o[0], 0, 0))
            elif op == ca.OP_INPUT:
                code.append((1, None, o[0], i[0], i[1]))
            elif op == ca.OP_OUTPUT:
                code.append((2, None, o[0], o[1], i[0]))
            elif op in BINARY:
                # x * x of one work entry is a square (nonnegative), not a product of two independent intervals
                fn = _sq if op == ca.OP_MUL and i[0] == i[1] else BINARY[op]
                code.append((5 if op in LIFTABLE else 3, (fn, op) if op in LIFTABLE else fn, o[0], i[0], i[1]))
            else:
                code.append((6 if op in LIFTABLE else 4, UNARY[op], o[0], i[0], 0))
        return code

    def run(self, inputs: Sequence[Sequence[arb]], selectors: list[arb] | None = None) -> list[list[arb]]:
        """The outputs (nonzeros of each) for inputs given as balls (nonzeros of each input).

        ``selectors``, if given, receives the enclosure of each lifted operation's selector, in the order of the
        instruction list (:class:`~assc_verify.certify.lifting.Lifted`).
        """
        w: list[Any] = [None] * self.work
        out: list[list[arb]] = [[arb(0)] * n for n in self.out_sizes]
        for kind, fn, o, a, b in self._code:
            if kind == 3:
                w[o] = fn(w[a], w[b])
            elif kind == 4:
                w[o] = fn(w[a])
            elif kind == 0:
                w[o] = fn
            elif kind == 1:
                w[o] = inputs[a][b]
            elif kind == 2:
                out[o][a] = w[b]
            elif kind == 5:
                if selectors is not None:  # before the output overwrites an argument's slot
                    selectors.append(_choice(w[a], w[b], fn[1]))
                w[o] = fn[0](w[a], w[b])
            else:
                if selectors is not None:
                    selectors.append(_sign(w[a]))  # sign's own value, and |a|'s selector rho
                w[o] = fn(w[a])
        return out


def _choice(a: arb, b: arb, op: int) -> arb:
    """fmax's (fmin's) selector tau, with fmax(a, b) = b + tau (a - b): 1 where a >= b (a <= b) on the whole box,
    0 where the other, [0, 1] where undecided."""
    (alo, ahi), (blo, bhi) = bounds(a), bounds(b)
    first = alo >= bhi if op == ca.OP_FMAX else ahi <= blo
    second = ahi <= blo if op == ca.OP_FMAX else alo >= bhi
    return arb(1) if first else arb(0) if second else interval(0.0, 1.0)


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


@dataclass(frozen=True)
class MeanValue:
    """The pieces of the mean-value form over a box: for every x of the box, f(x) lies in
    ``centres[c] + J (x - mids)`` for one of the cases c (the enumerated signs; one case for a smooth function).

    Attributes:
        centres: per case, the enclosure of f at the box's midpoint (stacked output nonzeros).
        jacobian: the enclosure of the Jacobian over the box, rows the stacked outputs, columns the stacked inputs.
        mids: the midpoint (stacked inputs) [the inputs' units].
        radius: the box's half-widths, rounded up, so that |x - mids| <= radius on the box.
    """

    centres: list[list[arb]]
    jacobian: list[list[arb]]
    mids: Array
    radius: Array


@dataclass
class IntervalFunction:
    """A CasADi SX function evaluated on intervals (:mod:`assc_verify.certify.interval`).

    Args:
        f: the function; inputs dense column vectors (or matrices, read by their nonzeros).
        centred: also build the mean-value form (its Jacobian is CasADi's, of the stacked outputs with respect to
            the stacked inputs); for a function with a non-smooth operation, of its lifted form (module
            docstring), or none if an operation cannot be lifted.
    """

    f: ca.Function
    centred: bool = True
    program: Program = field(init=False)
    jacobian: Program | None = field(init=False, default=None)
    lifted: Lifted | None = field(init=False, default=None)
    lifted_program: Program | None = field(init=False, default=None)
    sign_slopes: Program | None = field(init=False, default=None)
    """Where the lifted function is affine in its signs' selectors (no product of two of them, CasADi's structural
    second derivative): its derivative with respect to them, so that each case's centre is a sum instead of a
    run of the whole function (a Coulomb friction term, f = ... + F_c sign(v), is one)."""

    def __post_init__(self) -> None:
        self.program = Program.of(self.f)
        if not self.centred or not (self.program.smooth or self.program.liftable):
            return
        base = self.f
        if self.program.liftable:
            from assc_verify.certify.lifting import Lifted

            self.lifted = Lifted.of(self.f, self.program)
            self.lifted_program = Program.of(self.lifted.function)
            base = self.lifted.function
            xl = [ca.SX.sym(f"x{i}", base.sparsity_in(i)) for i in range(base.n_in())]
            yl = ca.vertcat(*[ca.vec(v) for v in base.call(xl)])
            signs = [k for k, kind in enumerate(self.lifted.kinds) if kind == ca.OP_SIGN]
            if signs:
                sig = ca.vertcat(*[xl[-1][k] for k in signs])
                slope = ca.jacobian(yl, sig)
                if ca.jacobian(ca.vec(slope), sig).nnz() == 0:
                    self.sign_slopes = Program.of(ca.Function(f"{self.f.name()}_sign_slopes", xl, [ca.densify(slope)]))
        x = [ca.SX.sym(f"x{i}", base.sparsity_in(i)) for i in range(base.n_in())]
        y = ca.vertcat(*[ca.vec(v) for v in base.call(x)])
        xs = ca.vertcat(*[ca.vec(v) for v in x[: self.f.n_in()]])  # not the selectors
        J = ca.jacobian(y, xs)
        # common subexpressions merged (CasADi's exact CSE): fewer instructions to run on intervals
        self.jacobian = Program.of(ca.Function(f"{self.f.name()}_jac", x, [ca.densify(J)], {"cse": True}))

    @property
    def smooth(self) -> bool:
        return self.program.smooth

    @property
    def has_centred_form(self) -> bool:
        """The mean-value form is available (a smooth function, or one whose non-smooth operations lift)."""
        return self.jacobian is not None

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

    def mean_value(self, box: Sequence[tuple[Array, Array]], selectors: list[arb] | None = None) -> MeanValue | None:
        """The mean-value form's pieces over ``box`` (:class:`MeanValue`), or None without a centred form.

        Args:
            selectors: the lifted operations' selectors over the box, if a natural pass already recorded them.
        """
        if self.jacobian is None:
            return None
        balls = self._balls(box)
        mids = [[arb(float(b.mid())) for b in inp] for inp in balls]
        mid = np.array([float(b.mid()) for inp in balls for b in inp])
        rad = np.array(
            [bounds(b - m)[1] for inp, minp in zip(balls, mids, strict=True) for b, m in zip(inp, minp, strict=True)]
        )
        if self.lifted is None:
            (J,) = self.jacobian.run(balls)
            centres = [[v for o in self.program.run(mids) for v in o]]
        else:
            assert self.lifted_program is not None
            if selectors is None:
                selectors = []
                self.program.run(balls, selectors)
            (J,) = self.jacobian.run([*balls, selectors])
            options = []
            for kind, s in zip(self.lifted.kinds, selectors, strict=True):
                lo, hi = bounds(s)
                values = [v for v in (-1, 0, 1) if lo <= v <= hi] if kind == ca.OP_SIGN and not s.is_exact() else [s]
                options.append([arb(v) if isinstance(v, int) else v for v in values])
            if math.prod(len(o) for o in options) > MAX_SIGN_CASES:
                options = [[s] for s in selectors]
            if self.sign_slopes is not None:  # affine in the signs: f(m, sigma) = f(m, 0) + slopes sigma
                zero = [
                    arb(0) if kind == ca.OP_SIGN else s for kind, s in zip(self.lifted.kinds, selectors, strict=True)
                ]
                base = [v for o in self.lifted_program.run([*mids, zero]) for v in o]
                (slopes,) = self.sign_slopes.run([*mids, zero])
                which = [k for k, kind in enumerate(self.lifted.kinds) if kind == ca.OP_SIGN]
                n_rows = len(base)
                centres = []
                for case in itertools.product(*options):
                    centre = list(base)
                    for col, k in enumerate(which):
                        if not case[k].is_zero():
                            for r in range(n_rows):
                                centre[r] = centre[r] + slopes[col * n_rows + r] * case[k]
                    centres.append(centre)
            else:
                centres = [
                    [v for o in self.lifted_program.run([*mids, list(case)]) for v in o]
                    for case in itertools.product(*options)
                ]
        n_out = sum(self.program.out_sizes)
        jac = [[J[c * n_out + r] for c in range(mid.size)] for r in range(n_out)]  # J is dense, column-major
        return MeanValue(centres, jac, mid, rad)

    def centred_form(self, box: Sequence[tuple[Array, Array]]) -> list[list[arb]] | None:
        """The mean-value enclosure f(m) + J(box) (box - m) (the hull over the lifted signs' cases), or None
        without a centred form."""
        mv = self.mean_value(box)
        if mv is None:
            return None
        dx = [interval(-r, r) for r in mv.radius]
        res = []
        for r, row in enumerate(mv.jacobian):
            spread = sum((j * d for j, d in zip(row, dx, strict=True)), arb(0))
            acc = mv.centres[0][r] + spread
            for case in mv.centres[1:]:
                acc = hull(acc, case[r] + spread)
            res.append(acc)
        out, k = [], 0
        for n in self.program.out_sizes:
            out.append(res[k : k + n])
            k += n
        return out

    def enclose(self, box: Sequence[tuple[Array, Array]], form: str = "both") -> Enclosure:
        """Bounds of every output nonzero over ``box`` (a (lower, upper) pair per input).

        Args:
            form: ``"natural"``, ``"centred"`` (where there is one: a smooth or liftable function) or ``"both"``
                (their intersection; the natural form alone where there is no centred form).
        """
        if form not in ("natural", "centred", "both"):
            raise OptionError("form", form, "must be 'natural', 'centred' or 'both'")
        nat = self.natural(box) if form != "centred" else None
        cen = self.centred_form(box) if form != "natural" else None
        if form == "centred" and cen is None:
            raise OptionError(
                "form", form, f"{self.f.name()} has a non-smooth operation that does not lift; use the natural form"
            )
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
