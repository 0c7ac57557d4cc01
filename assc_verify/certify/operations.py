"""How each CasADi operation is enclosed on arb balls: its interval operation, and where its derivative's
enclosure fails to bound its difference quotients over a box (:data:`RULES`; the audit behind the enclosures of
:mod:`assc_verify.certify.interval`, whose module docstring says what each kind of rule means)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
from flint import arb

from assc_verify.errors import OptionError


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


def _integer_exponent(b: arb) -> int | None:
    """The exponent as an int where it is one exact small integer (|n| <= 64), else None."""
    if b.is_exact() and b.is_finite():
        v = float(b.mid())
        if v == round(v) and abs(v) <= 64:
            return int(round(v))
    return None


def _pow(a: arb, b: arb) -> arb:
    """a^b: repeated products for a small integer exponent (any sign of a), exp(b log a) otherwise (a > 0)."""
    n = _integer_exponent(b)
    if n is None:
        return (b * a.log()).exp()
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


def _atan2(y: arb, x: arb) -> arb:
    """atan2(y, x), on a box that meets the branch cut (y = 0, x <= 0) the whole range [-pi, pi]: the function
    jumps by 2 pi across the cut, and on the cut a double's signed zero picks either end (atan2(-0.0, -1) is
    -pi in IEEE arithmetic, pi for the real numbers)."""
    if y.contains(0) and not x > 0:
        return hull(-arb.pi(), arb.pi())
    return arb.atan2(y, x)


def _if_else_zero(c: arb, x: arb) -> arb:
    t = _truth(c)
    if t.is_zero():
        return arb(0)
    if t.is_exact():  # certainly true
        return x
    return hull(_fmin(arb(0), x), _fmax(arb(0), x))


# Guards: given the enclosures of an operation's arguments over a box, True where the box may meet a point at
# which the operation's derivative enclosure does not bound its difference quotients (a jump, a pole, a kink or
# the edge of its domain).  Enclosures are wider than the true ranges, so a guard may fire where the true
# arguments keep away from the set, never the other way round.
def _meets_zero(a: arb, b: arb | None = None) -> bool:
    return bool(a.contains(0))


def _meets_nonpositive(a: arb, b: arb | None = None) -> bool:
    return not a > 0


def _meets_unit(a: arb, b: arb | None = None) -> bool:
    return not (a > -1 and a < 1)


def _meets_below_one(a: arb, b: arb | None = None) -> bool:
    return not a > 1


def _meets_below_minus_one(a: arb, b: arb | None = None) -> bool:
    return not a > -1


def _meets_pole_of_tan(a: arb, b: arb | None = None) -> bool:
    return bool(a.cos().contains(0))


def _meets_cut_of_atan2(y: arb, x: arb | None = None) -> bool:
    assert x is not None
    return bool(y.contains(0)) and not x > 0


def _meets_origin(a: arb, b: arb | None = None) -> bool:
    assert b is not None
    return bool(a.contains(0)) and bool(b.contains(0))


def _meets_denominator_zero(a: arb, b: arb | None = None) -> bool:
    assert b is not None
    return bool(b.contains(0))


def _meets_pow_singularity(a: arb, b: arb | None = None) -> bool:
    """a^b: a non-integer exponent at a base <= 0 (sqrt's kink at 0, the edge of the domain), a negative
    integer one at a base holding 0 (a pole)."""
    assert b is not None
    n = _integer_exponent(b)
    if n is None:
        return not a > 0
    return n < 0 and bool(a.contains(0))


@dataclass(frozen=True)
class Rule:
    """How one CasADi operation is enclosed (:data:`RULES`).

    Attributes:
        name: CasADi's name, lower case, without ``OP_``.
        kind: ``"smooth"`` (the mean-value form holds on every box), ``"guarded"`` (it holds on a box whose
            arguments keep away from ``where``; on any other box the natural form alone is used), ``"lifted"``
            (:mod:`~assc_verify.certify.lifting`), ``"natural"`` (a jump where the derivative is zero: a function
            using it has the natural form only) or ``"refused"`` (no interval form here: a function using it is
            refused by name).
        where: for a guarded operation, the set where the derivative enclosure does not bound the difference
            quotients; for a refused one, why it is refused.
        arity: 1 or 2 arguments (0 for the instruction list's own input, output and constant, and refused ones).
        fn: the interval operation (None for refused ones and the instruction list's own input, output and
            constant).
        guard: for a guarded operation, the test of its arguments' enclosures (True: the box may meet ``where``).
    """

    name: str
    kind: str
    where: str = ""
    arity: int = 0
    fn: Callable[..., arb] | None = field(default=None, repr=False)
    guard: Callable[..., bool] | None = field(default=None, repr=False)

    @property
    def enclosure(self) -> str:
        """How the operation is enclosed, in one sentence (a certificate's assumptions list it)."""
        return {
            "smooth": "natural and mean-value forms (differentiable everywhere)",
            "guarded": f"natural and mean-value forms; the natural form alone on boxes that may meet {self.where}",
            "lifted": "natural form, and the mean-value form of its lifting (a sign's undecided values enumerated, "
            "fmax's, fmin's and |.|'s selectors carried as intervals)",
            "natural": "natural form only (it jumps where its derivative is zero: no mean-value form holds)",
            "refused": f"refused ({self.where})",
        }[self.kind]


def _rules() -> dict[int, Rule]:
    s, g, lifted, nat = "smooth", "guarded", "lifted", "natural"
    # (operation, arity, kind, where, interval operation, guard)
    table: list[tuple[int, int, str, str, Callable[..., arb], Callable[..., bool] | None]] = [
        (ca.OP_ASSIGN, 1, s, "", lambda a: a, None),
        (ca.OP_ADD, 2, s, "", lambda a, b: a + b, None),
        (ca.OP_SUB, 2, s, "", lambda a, b: a - b, None),
        (ca.OP_MUL, 2, s, "", lambda a, b: a * b, None),
        (ca.OP_NEG, 1, s, "", lambda a: -a, None),
        (ca.OP_TWICE, 1, s, "", lambda a: 2 * a, None),
        (ca.OP_SQ, 1, s, "", _sq, None),
        (ca.OP_EXP, 1, s, "", lambda a: a.exp(), None),
        (ca.OP_EXPM1, 1, s, "", lambda a: a.expm1(), None),
        (ca.OP_SIN, 1, s, "", lambda a: a.sin(), None),
        (ca.OP_COS, 1, s, "", lambda a: a.cos(), None),
        (ca.OP_ATAN, 1, s, "", lambda a: a.atan(), None),
        (ca.OP_SINH, 1, s, "", lambda a: a.sinh(), None),
        (ca.OP_COSH, 1, s, "", lambda a: a.cosh(), None),
        (ca.OP_TANH, 1, s, "", lambda a: a.tanh(), None),
        (ca.OP_ASINH, 1, s, "", lambda a: a.asinh(), None),
        (ca.OP_ERF, 1, s, "", lambda a: a.erf(), None),
        (ca.OP_DIV, 2, g, "a zero denominator (a pole)", lambda a, b: a / b, _meets_denominator_zero),
        (ca.OP_INV, 1, g, "zero (a pole)", lambda a: 1 / a, _meets_zero),
        (ca.OP_LOG, 1, g, "an argument <= 0 (the edge of its domain)", lambda a: a.log(), _meets_nonpositive),
        (ca.OP_LOG1P, 1, g, "an argument <= -1 (the edge of its domain)", lambda a: a.log1p(), _meets_below_minus_one),
        (ca.OP_SQRT, 1, g, "an argument <= 0 (its kink at 0, the edge of its domain)", nonneg_sqrt, _meets_nonpositive),
        (ca.OP_TAN, 1, g, "a pole pi/2 + k pi", lambda a: a.tan(), _meets_pole_of_tan),
        (ca.OP_ASIN, 1, g, "|argument| >= 1 (the edges of its domain)", lambda a: a.asin(), _meets_unit),
        (ca.OP_ACOS, 1, g, "|argument| >= 1 (the edges of its domain)", lambda a: a.acos(), _meets_unit),
        (ca.OP_ATANH, 1, g, "|argument| >= 1 (its poles)", lambda a: a.atanh(), _meets_unit),
        (ca.OP_ACOSH, 1, g, "an argument <= 1 (the edge of its domain)", lambda a: a.acosh(), _meets_below_one),
        (ca.OP_ATAN2, 2, g, "the branch cut y = 0, x <= 0 (a jump of 2 pi) or the origin", _atan2, _meets_cut_of_atan2),
        (ca.OP_HYPOT, 2, g, "the origin (a kink)", lambda a, b: nonneg_sqrt(_sq(a) + _sq(b)), _meets_origin),
        (ca.OP_POW, 2, g, "a base <= 0 under a non-integer exponent, or 0 under a negative one", _pow,
         _meets_pow_singularity),
        (ca.OP_CONSTPOW, 2, g, "a base <= 0 under a non-integer exponent, or 0 under a negative one", _pow,
         _meets_pow_singularity),
        (ca.OP_SIGN, 1, lifted, "", _sign, None),
        (ca.OP_FABS, 1, lifted, "", _abs, None),
        (ca.OP_FMIN, 2, lifted, "", _fmin, None),
        (ca.OP_FMAX, 2, lifted, "", _fmax, None),
        (ca.OP_FLOOR, 1, nat, "", lambda a: a.floor(), None),
        (ca.OP_CEIL, 1, nat, "", lambda a: a.ceil(), None),
        (ca.OP_IF_ELSE_ZERO, 2, nat, "", _if_else_zero, None),
        (ca.OP_NOT, 1, nat, "", lambda a: arb(1) - _truth(a), None),
        (ca.OP_AND, 2, nat, "", lambda a, b: _truth(a) * _truth(b), None),
        (ca.OP_OR, 2, nat, "", lambda a, b: arb(1) - (arb(1) - _truth(a)) * (arb(1) - _truth(b)), None),
    ]  # fmt: skip
    comparisons = (ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE)
    table += [(op, 2, nat, "", functools.partial(_compare, op=op), None) for op in comparisons]
    rules = {op: Rule(_name(op), kind, where, arity, fn, guard) for op, arity, kind, where, fn, guard in table}
    for op in (ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT):
        rules[op] = Rule(_name(op), "smooth", arity=0)
    reasons = {
        ca.OP_FMOD: "a jump at every multiple of the divisor, and no interval form written here",
        ca.OP_REMAINDER: "a jump half-way between multiples of the divisor, and no interval form written here",
        ca.OP_COPYSIGN: "a jump where the second argument changes sign, and no interval form written here",
        ca.OP_ERFINV: "Arb has no inverse error function",
        ca.OP_PRINTME: "a debugging print",
        ca.OP_CALL: "a call of another function (a lookup table, an external): its code is not in the instruction list",
    }
    for k in dir(ca):
        op = getattr(ca, k)
        if k.startswith("OP_") and isinstance(op, int) and op not in rules:
            rules[op] = Rule(_name(op), "refused", reasons.get(op, "not an operation of an SX instruction list"))
    return rules


def _name(op: int) -> str:
    names = [k for k in dir(ca) if k.startswith("OP_") and getattr(ca, k) == op]
    return names[0][3:].lower() if names else str(op)


RULES: dict[int, Rule] = _rules()
"""Every operation code CasADi defines, and how it is enclosed (:class:`Rule`): the audit of where a derivative
enclosure fails to bound the difference quotients over a box."""
UNARY = {op: r.fn for op, r in RULES.items() if r.arity == 1}
BINARY = {op: r.fn for op, r in RULES.items() if r.arity == 2}
NON_SMOOTH = frozenset(op for op, r in RULES.items() if r.kind in ("lifted", "natural"))
"""Operations without a derivative everywhere, whose jump or kink the mean-value form cannot cross."""
LIFTABLE = frozenset(op for op, r in RULES.items() if r.kind == "lifted")
"""The non-smooth operations the centred form lifts (module docstring); any other one leaves the natural form only."""
GUARDED = {op: r.guard for op, r in RULES.items() if r.kind == "guarded"}
"""The operations whose mean-value form holds only on boxes away from a set (:attr:`Rule.where`), with the test."""
SUPPORTED = frozenset(UNARY) | frozenset(BINARY) | {ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT}
