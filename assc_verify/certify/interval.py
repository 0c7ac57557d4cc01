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
  order).  :meth:`IntervalFunction.enclose` intersects the two (both hold, so their intersection does);
* **affine** (asked for with ``affine=True``): affine arithmetic, one noise symbol per input entry, so that the
  dependency between an angle's many occurrences is kept to first order through every instruction
  (:mod:`assc_verify.certify.affine`, which says why this form and not a Taylor model); second order like the
  centred form, and several times narrower on a six-joint arm's rigid-body terms, whose Jacobian the centred
  form encloses in the natural form.  ``enclose`` then intersects all three.

The mean-value form needs a function differentiable on the box, with a derivative whose enclosure bounds the
difference quotients there (the rules, :class:`Rule` and :data:`RULES`, live in
:mod:`assc_verify.certify.operations`).  :data:`RULES` is the audit of every operation code CasADi defines against that
need (each rule's ``kind``; :meth:`IntervalFunction.operations` and a certificate's ``operations`` list the ones
met and how each was enclosed):

* **smooth** (+, *, sin, exp, ...): differentiable everywhere;
* **guarded**: differentiable except on a set (:attr:`Rule.where`): atan2's branch cut (y = 0, x <= 0, a jump of
  2 pi with a bounded derivative), the poles of a quotient, 1/x and tan, the kink of sqrt and of a non-integer
  power at 0, the ends of the domains of log, asin, acos, atanh and acosh, hypot's kink at the origin.  The
  natural pass tests each such operation's argument enclosures; on a box that may meet the set, the mean-value
  form is not used (the natural form alone; counted in :attr:`IntervalFunction.withheld`).  At the poles and
  kinks the derivative's own enclosure is unbounded as well, so there the guard is a second line of defence;
  at atan2's cut it is the only one.  On the cut atan2's natural form is [-pi, pi] (a double's signed zero picks
  either end);
* **lifted**: sign, fmax, fmin and |.| (below);
* **natural**: floor, ceil, the comparisons, if_else and the logical operations jump where their derivative is
  zero: a function using one has the natural form only;
* **refused**: fmod, remainder, copysign, erfinv, a call of another function and CasADi's matrix operations
  (which an SX instruction list does not hold) have no interval form here; a function using one is refused by
  name.

The four liftable operations are handled by **lifting** (:class:`~assc_verify.certify.lifting.Lifted`): each
sign(a) is replaced by a selector sigma, each fmax(a, b) and fmin(a, b) by b + tau (a - b), each |a| by
rho a, so that the lifted function
g(x, selectors) is smooth in x for fixed selectors, and f(x) = g(x, selectors(x)).  On a box the natural pass
encloses every selector (sigma in {-1, 0, 1}, tau in [0, 1], rho in [-1, 1], or a single value where the
branch is decided on the whole box).  Then for every x of the box, f(x) = g(m, s) + J_x(xi, s)(x - m) with
s = selectors(x) (the mean-value theorem for g(., s)), so f(box) lies in the union over the enclosed selectors
of g(m, S) + J_x(box, S)(box - m).  The signs (discontinuous: their jump is not small with the box) are
enumerated over their possible values; tau and rho are carried as intervals.  For a fixed selector the lifted
function's operations see wider arguments than the function's own (rho a for |a|), so the guards of a lifted
function test the lifted function's natural pass over the box and the selectors' enclosures.

Why an interpreter written here: CasADi has no interval arithmetic, and the interval libraries on the package
index (python-flint's arb, Codac's IBEX intervals) take expressions of their own.  Walking the Function's
instruction list reaches every operation CasADi emits (among them atan2, fmin/fmax and if_else) with no second
copy of the expressions.  Arb rather than Codac: the library's functions are trigonometric and branchy scalar
code, which arb balls cover operation by operation with rigorous outward rounding, and its wheels are small;
Codac's strength (contractors on constraint networks) is not what the branch and bound here needs.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from flint import arb
from numpy.typing import NDArray

from assc_verify.certify.affine import run_affine
from assc_verify.certify.lifting import Lifted
from assc_verify.certify.operations import LIFTABLE, NON_SMOOTH, RULES, bounds, hull, interval
from assc_verify.certify.program import Program
from assc_verify.errors import ArgumentTypeError, OptionError

Array = NDArray[np.float64]


MAX_SIGN_CASES = 81
"""Most combinations of undecided signs enumerated on one box (four signs); past it they are carried as intervals."""


@dataclass(frozen=True)
class Enclosure:
    """Enclosures of a function's outputs over a box.

    Attributes:
        lower, upper: per output, the bounds of each nonzero (column-major), doubles rounded outward.
        form: ``"natural"``, ``"centred"``, ``"affine"`` or ``"both"`` (the intersection of more than one).
        withheld: the guarded operations whose set the box may meet (:attr:`Rule.where`), for which the
            mean-value form was not used on it (the natural form alone then).
        jacobian: where the mean-value form was used, the enclosure of the Jacobian over the box (rows the
            stacked output nonzeros, columns the stacked inputs); else None.
    """

    lower: list[Array]
    upper: list[Array]
    form: str
    withheld: tuple[str, ...] = ()
    jacobian: list[list[arb]] | None = field(default=None, repr=False, compare=False)

    def width(self, k: int = 0) -> Array:
        return self.upper[k] - self.lower[k]

    @property
    def slopes(self) -> Array | None:
        """|df_r/dx_j| over the box as doubles (|midpoint| + radius of the Jacobian's enclosure, to a rounding:
        for choosing a side to split, not for a bound), which times the box's widths is each side's smear (how
        much of an output's width a side can be charged with); None without the mean-value form."""
        if self.jacobian is None:
            return None
        return np.array([[abs(float(j.mid())) + float(j.rad()) for j in row] for row in self.jacobian])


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


@dataclass(frozen=True)
class NaturalPass:
    """One natural pass over a box: the input balls, the outputs' enclosures, the lifted operations' selectors and
    the guarded operations whose set the box may meet (the mean-value form is then not used on it)."""

    balls: list[list[arb]]
    outputs: list[list[arb]]
    selectors: list[arb]
    hazards: frozenset[int]


@dataclass(frozen=True)
class OperationUse:
    """One operation a certificate's function used, and how it was enclosed (a certificate's assumptions).

    Attributes:
        operation: CasADi's name (lower case, without ``OP_``).
        instructions: how many instructions of the function use it.
        enclosure: how it was enclosed (:attr:`Rule.enclosure`, or why the function has the natural form only).
        natural_boxes: boxes on which the mean-value form was not used because they may meet the operation's set
            (:attr:`Rule.where`; 0 for an operation without one).
    """

    operation: str
    instructions: int
    enclosure: str
    natural_boxes: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "operation": self.operation,
            "instructions": self.instructions,
            "enclosure": self.enclosure,
            "natural_boxes": self.natural_boxes,
        }


def operations_used(
    functions: Sequence[IntervalFunction], since: Sequence[dict[int, int]] | None = None
) -> tuple[OperationUse, ...]:
    """The operations the functions use, merged by name, each with how it was enclosed and on how many boxes the
    natural form alone was used for it (counted from ``since``, each function's :attr:`IntervalFunction.withheld`
    at the start)."""
    merged: dict[str, list[Any]] = {}
    for k, F in enumerate(functions):
        before = since[k] if since is not None else {}
        for op, n in F.program.counts.items():
            how = F.how_enclosed(op)
            entry = merged.setdefault(RULES[op].name, [0, how, 0])
            entry[0] += n
            entry[2] += F.withheld.get(op, 0) - before.get(op, 0)
            if how != entry[1]:  # the same operation in a function with the natural form only
                entry[1] = f"{entry[1]}; in {F.f.name()}: {how}"
    return tuple(OperationUse(name, n, how, boxes) for name, (n, how, boxes) in sorted(merged.items()))


def describe_operations(uses: Sequence[OperationUse | dict[str, Any]]) -> str:
    """A certificate's assumptions in one sentence: the operations met, grouped by how they were enclosed, with
    the boxes on which a guarded one left the natural form alone (uses as :class:`OperationUse` or their dicts)."""
    groups: dict[str, list[str]] = {}
    for u in uses:
        d = u.to_dict() if isinstance(u, OperationUse) else u
        boxes = int(d.get("natural_boxes", 0))
        name = d["operation"] + (f" (natural form alone on {boxes} boxes)" if boxes else "")
        groups.setdefault(d["enclosure"], []).append(name)
    if not groups:
        return "no operation enclosed"
    return "; ".join(f"{', '.join(names)}: {how}" for how, names in groups.items())


def merge_operations(parts: Sequence[Sequence[OperationUse]]) -> tuple[OperationUse, ...]:
    """The operations of several searches (slices of one box, or the brackets of one certificate): each operation
    once, with the largest instruction count, its boxes enclosed in the natural form alone added up, and every
    distinct way it was enclosed."""
    merged: dict[str, OperationUse] = {}
    for uses in parts:
        for u in uses:
            old = merged.get(u.operation)
            if old is None:
                merged[u.operation] = u
                continue
            how = old.enclosure if u.enclosure in old.enclosure else f"{old.enclosure}; elsewhere {u.enclosure}"
            merged[u.operation] = dataclasses.replace(
                old,
                instructions=max(old.instructions, u.instructions),
                enclosure=how,
                natural_boxes=old.natural_boxes + u.natural_boxes,
            )
    return tuple(merged[k] for k in sorted(merged))


@dataclass
class IntervalFunction:
    """A CasADi SX function evaluated on intervals (:mod:`assc_verify.certify.interval`).

    Args:
        f: the function; inputs dense column vectors (or matrices, read by their nonzeros).
        centred: also build the mean-value form (its Jacobian is CasADi's, of the stacked outputs with respect to
            the stacked inputs); for a function with a non-smooth operation, of its lifted form (module
            docstring), or none if an operation cannot be lifted.
        affine: also intersect the affine form (:mod:`assc_verify.certify.affine`) in :meth:`enclose`: narrower
            where a function's inputs enter many of its instructions (a robot's rigid-body terms), at about four
            times the cost of the other two forms on a six-joint arm's M.
    """

    f: ca.Function
    centred: bool = True
    affine: bool = False
    program: Program = field(init=False)
    jacobian: Program | None = field(init=False, default=None)
    lifted: Lifted | None = field(init=False, default=None)
    lifted_program: Program | None = field(init=False, default=None)
    withheld: dict[int, int] = field(init=False, default_factory=dict, compare=False)
    """Per guarded operation, the boxes on which the mean-value form was not used because they may meet the
    operation's set (:attr:`Rule.where`), counted over this object's life."""
    sign_slopes: Program | None = field(init=False, default=None)
    """Where the lifted function is affine in its signs' selectors (no product of two of them, CasADi's structural
    second derivative): its derivative with respect to them, so that each case's centre is a sum instead of a
    run of the whole function (a Coulomb friction term, f = ... + F_c sign(v), is one)."""

    def __post_init__(self) -> None:
        if not isinstance(self.f, ca.Function):
            raise ArgumentTypeError("f", self.f, "a CasADi SX Function (a Python function has no instruction list)")
        self.program = Program.of(self.f)
        if not self.centred or not (self.program.smooth or self.program.liftable):
            return
        base = self.f
        if self.program.liftable:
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

    def how_enclosed(self, op: int) -> str:
        """How this function's operation ``op`` is enclosed: its rule's sentence where the function has a centred
        form, else the natural form (and why)."""
        if self.has_centred_form:
            return RULES[op].enclosure
        if not self.centred:
            return "natural form only (the centred form was not asked for)"
        blockers = sorted(RULES[o].name for o in self.program.counts if o in NON_SMOOTH and o not in LIFTABLE)
        return f"natural form only (the function uses {', '.join(blockers)}, which does not lift)"

    def operations(self) -> tuple[OperationUse, ...]:
        """The operations this function uses, each with how it is enclosed (and so far on how many boxes the
        natural form alone was used for it)."""
        return operations_used([self])

    def natural(self, box: Sequence[tuple[Array, Array]]) -> list[list[arb]]:
        """The natural enclosure: balls per output nonzero."""
        return self.program.run(self._balls(box))

    def natural_pass(self, box: Sequence[tuple[Array, Array]]) -> NaturalPass:
        """The natural enclosure over ``box`` with the selectors and hazards the mean-value form needs.

        The hazards are those of the function the mean-value form expands: for a lifted function, the lifted one
        over the box and the selectors' enclosures (for a fixed selector its operations' arguments range over
        more than the original's: rho a for |a|, b + tau (a - b) for fmax), so that one is run for them.
        """
        balls = self._balls(box)
        selectors: list[arb] = []
        hazards: set[int] = set()
        expanded = self.lifted_program if self.lifted_program is not None else self.program
        check = self.jacobian is not None and expanded.guarded
        outputs = self.program.run(
            balls, selectors if self.lifted is not None else None, hazards if check and self.lifted is None else None
        )
        if check and self.lifted_program is not None:
            self.lifted_program.run([*balls, selectors], None, hazards)
        return NaturalPass(balls, outputs, selectors, frozenset(hazards))

    def mean_value(self, box: Sequence[tuple[Array, Array]], natural: NaturalPass | None = None) -> MeanValue | None:
        """The mean-value form's pieces over ``box`` (:class:`MeanValue`), or None where it does not hold: without
        a centred form, or on a box that may meet a guarded operation's set (:attr:`Rule.where`; counted in
        :attr:`withheld`).

        Args:
            natural: the natural pass over the same box, if one was made already (:meth:`natural_pass`).
        """
        if self.jacobian is None:
            return None
        if natural is None:
            natural = self.natural_pass(box)
        if natural.hazards:
            for op in natural.hazards:
                self.withheld[op] = self.withheld.get(op, 0) + 1
            return None
        balls = natural.balls
        mids = [[arb(float(b.mid())) for b in inp] for inp in balls]
        mid, rad = _symbols(balls)
        if self.lifted is None:
            (J,) = self.jacobian.run(balls)
            centres = [[v for o in self.program.run(mids) for v in o]]
        else:
            assert self.lifted_program is not None
            selectors = natural.selectors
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

    def centred_form(
        self, box: Sequence[tuple[Array, Array]], natural: NaturalPass | None = None
    ) -> list[list[arb]] | None:
        """The mean-value enclosure f(m) + J(box) (box - m) (the hull over the lifted signs' cases), or None where
        the mean-value form does not hold (:meth:`mean_value`)."""
        mv = self.mean_value(box, natural)
        return None if mv is None else self._centred(mv)

    def _centred(self, mv: MeanValue) -> list[list[arb]]:
        """The mean-value enclosure of :meth:`centred_form` from its pieces."""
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
            form: ``"natural"``, ``"centred"`` (where the mean-value form holds: a smooth or liftable function, on
                a box away from every guarded operation's set), ``"affine"`` (the affine form alone, whatever
                ``affine`` says; infinite bounds where it bounds nothing) or ``"both"`` (the intersection of the
                natural form, the mean-value form where it holds, and the affine form where ``affine`` asks).

        Raises:
            OptionError: an unknown form, a bad box, or ``"centred"`` where the mean-value form does not hold.
        """
        if form not in ("natural", "centred", "affine", "both"):
            raise OptionError("form", form, "must be 'natural', 'centred', 'affine' or 'both'")
        natural = self.natural_pass(box)
        mv = self.mean_value(box, natural) if form in ("centred", "both") else None
        cen = None if mv is None else self._centred(mv)
        with_affine = form == "affine" or (form == "both" and self.affine)
        aff = run_affine(self.program, *_symbols(natural.balls)) if with_affine else None
        withheld = tuple(sorted(RULES[op].name for op in natural.hazards)) if self.jacobian is not None else ()
        if form == "centred" and cen is None:
            why = (
                f"the box may meet {', '.join(RULES[op].where for op in sorted(natural.hazards))}"
                if withheld
                else "it has a non-smooth operation that does not lift"
            )
            raise OptionError("form", form, f"{self.f.name()} has no mean-value form here: {why}; use 'both'")
        nat = natural.outputs if form in ("natural", "both") else None
        lows, ups = [], []
        for k, n in enumerate(self.program.out_sizes):
            lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
            for src in (nat, cen, aff):
                if src is None:
                    continue
                b = np.array([bounds(v) if v.is_finite() else (-np.inf, np.inf) for v in src[k]]).reshape(n, 2)
                lo, hi = np.maximum(lo, b[:, 0]), np.minimum(hi, b[:, 1])
            lows.append(lo)
            ups.append(hi)
        given = [name for name, src in (("natural", nat), ("centred", cen), ("affine", aff)) if src is not None]
        used = given[0] if len(given) == 1 else "both"
        return Enclosure(lows, ups, used, withheld, None if mv is None else mv.jacobian)


def _symbols(balls: Sequence[Sequence[arb]]) -> tuple[Array, Array]:
    """(midpoints, radii) of a box's stacked input balls, as doubles: each radius rounded up, so that every
    point x of the box has |x - midpoint| <= radius (the mean-value and affine forms' expansion points)."""
    mid = np.array([float(b.mid()) for inp in balls for b in inp])
    rad = np.array([bounds(b - arb(m))[1] for b, m in zip((b for inp in balls for b in inp), mid, strict=True)])
    return mid, rad
