"""Soundness of the interval enclosures at the places where an operation is not smooth.

For every operation CasADi can put in an SX instruction list that :mod:`assc_verify.certify.interval` encloses
(its :data:`~assc_verify.certify.operations.RULES`), random boxes are drawn *across* the operation's jumps, kinks,
poles and domain edges (atan2's branch cut, sign's and floor's jumps, |a|'s and fmax's kinks, sqrt and pow at 0,
tan's poles, the ends of asin's domain, ...), 200 boxes of 500 points each (their corners, and the points of the
set itself that lie in the box, among them): 100,000 points per operation.

Two independent computations must agree: CasADi's double-precision value at each point, and the enclosure of
the box (natural and mean-value forms intersected, and the mean-value form alone wherever the module uses it);
every point value lies inside, to 4 units in the last place of the value (the point evaluation's own rounding).
Points where CasADi's value is NaN are outside the operation's domain (sqrt and log of a negative number) and
carry no claim.  Each operation is tried bare and beside a lifted sign (so the mean-value form goes through the
lifting), and a guard switched off is caught by the same check.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from assc_verify.certify import operations
from assc_verify.certify.bnb import maximise
from assc_verify.certify.interval import (
    IntervalFunction,
    bounds,
    describe_operations,
    merge_operations,
    operations_used,
)

EPS = np.finfo(float).eps
BOXES, POINTS = 200, 500
HALF_PI = math.pi / 2

a, b = ca.SX.sym("a"), ca.SX.sym("b")
WIDE = [(-3.0, 3.0)]
NEAR_ZERO = [(-0.05, 0.05)]
NEAR_UNITS = [(0.9, 1.1), (-1.1, -0.9)]

# operation -> (expression, where a's box centres are drawn, where b's are (None: one argument), the points of
# the operation's set for a and for b: a box sometimes shrinks to one, and the ones a box holds are sampled)
CASES: dict[str, tuple] = {
    "add": (a + b, WIDE, WIDE, (), ()),
    "sub": (a - b, WIDE, WIDE, (), ()),
    "mul": (a * b, NEAR_ZERO, WIDE, (0.0,), ()),
    "div": (a / b, WIDE, NEAR_ZERO, (), (0.0, -0.0)),
    "neg": (-a, WIDE, None, (), ()),
    "twice": (2 * a, WIDE, None, (), ()),
    "sq": (a**2, NEAR_ZERO, None, (0.0,), ()),
    "exp": (ca.exp(a), WIDE, None, (), ()),
    "expm1": (ca.expm1(a), NEAR_ZERO, None, (0.0,), ()),
    "sin": (ca.sin(a), [(-7.0, 7.0)], None, (), ()),
    "cos": (ca.cos(a), [(-7.0, 7.0)], None, (), ()),
    "atan": (ca.atan(a), WIDE, None, (), ()),
    "sinh": (ca.sinh(a), WIDE, None, (), ()),
    "cosh": (ca.cosh(a), WIDE, None, (), ()),
    "tanh": (ca.tanh(a), WIDE, None, (), ()),
    "asinh": (ca.asinh(a), WIDE, None, (), ()),
    "erf": (ca.erf(a), WIDE, None, (), ()),
    "inv": (1 / a, NEAR_ZERO, None, (0.0, -0.0), ()),
    "log": (ca.log(a), [(-0.05, 0.3)], None, (0.0,), ()),
    "log1p": (ca.log1p(a), [(-1.05, -0.7)], None, (-1.0,), ()),
    "sqrt": (ca.sqrt(a), [(-0.05, 0.3)], None, (0.0, -0.0), ()),
    "tan": (ca.tan(a), [(HALF_PI - 0.1, HALF_PI + 0.1), (-HALF_PI - 0.1, -HALF_PI + 0.1)], None, (HALF_PI,), ()),
    "asin": (ca.asin(a), NEAR_UNITS, None, (1.0, -1.0), ()),
    "acos": (ca.acos(a), NEAR_UNITS, None, (1.0, -1.0), ()),
    "atanh": (ca.atanh(a), NEAR_UNITS, None, (1.0, -1.0), ()),
    "acosh": (ca.acosh(a), [(0.9, 1.3)], None, (1.0,), ()),
    "atan2": (ca.atan2(a, b), NEAR_ZERO, [(-3.0, 0.2)], (0.0, -0.0), (0.0, -0.0, -1.0)),
    "hypot": (ca.hypot(a, b), NEAR_ZERO, NEAR_ZERO, (0.0,), (0.0,)),
    "pow": (a**b, [(-0.05, 0.3)], [(-2.5, 2.5)], (0.0,), (-2.0, -1.0, 0.0, 0.5, 1.0, 2.0)),
    "constpow": (a**2.5, [(-0.05, 0.3)], None, (0.0,), ()),
    "sign": (ca.sign(a), NEAR_ZERO, None, (0.0, -0.0), ()),
    "fabs": (ca.fabs(a), NEAR_ZERO, None, (0.0, -0.0), ()),
    "fmin": (ca.fmin(a, b), [(-1.0, 1.0)], [(-1.0, 1.0)], (), ()),
    "fmax": (ca.fmax(a, b), [(-1.0, 1.0)], [(-1.0, 1.0)], (), ()),
    "floor": (ca.floor(a), [(-2.1, -1.9), (0.9, 1.1)], None, (-2.0, 1.0), ()),
    "ceil": (ca.ceil(a), [(-2.1, -1.9), (0.9, 1.1)], None, (-2.0, 1.0), ()),
    "if_else_zero": (ca.if_else(a < b, a * b, a - b), [(-1.0, 1.0)], [(-1.0, 1.0)], (), ()),
    "lt": (a < b, [(-1.0, 1.0)], [(-1.0, 1.0)], (), ()),
    "le": (a <= b, [(-1.0, 1.0)], [(-1.0, 1.0)], (), ()),
    "eq": (a == b, [(-1.0, 1.0)], [(-1.0, 1.0)], (0.0,), (0.0,)),
    "ne": (a != b, [(-1.0, 1.0)], [(-1.0, 1.0)], (0.0,), (0.0,)),
    "not": (ca.logic_not(a > 0), NEAR_ZERO, None, (0.0,), ()),
    "and": (ca.logic_and(a > 0, b > 0), NEAR_ZERO, NEAR_ZERO, (0.0,), (0.0,)),
    "or": (ca.logic_or(a > 0, b > 0), NEAR_ZERO, NEAR_ZERO, (0.0,), (0.0,)),
    # the lifting widens an operation's arguments: x = fmax(a, 0.5) is >= 0.5, but its lifting 0.5 + tau (a - 0.5)
    # reaches below 0 for tau in [0, 1], so the guard must test the lifted function's arguments
    "atan2 of a lifted fmax": (ca.atan2(b, ca.fmax(a, 0.5)), [(-1.0, 1.0)], NEAR_ZERO, (), (0.0, -0.0)),
}
NOT_EMITTED = {"assign"}
"""Operations in the table of rules that CasADi does not put in an SX function's instruction list (an SX
expression a = b is the same node), so no expression here can contain them."""


def _draw_side(rng: np.random.Generator, centres: list, special: tuple) -> tuple[float, float]:
    if special and rng.random() < 0.15:  # a point box on the set itself
        v = float(rng.choice(special))
        return v, v
    lo_c, hi_c = centres[int(rng.integers(len(centres)))]
    c = rng.uniform(lo_c, hi_c)
    h = 10 ** rng.uniform(-6, 0) * (hi_c - lo_c) * (rng.random() < 0.9)
    return c - h, c + h


def _points(rng: np.random.Generator, lo: float, hi: float, special: tuple) -> np.ndarray:
    p = lo + (hi - lo) * rng.random(POINTS)
    p[0], p[1] = lo, hi
    on_set = [s for s in special if lo <= s <= hi]
    for k, s in enumerate(on_set):
        p[2 + k] = s  # the set's points in the box, signed zeros included
    return p


def _violations(expr, ra, rb, sa, sb, seed: int = 0, form: str = "both") -> tuple[int, int]:
    """(points outside their box's enclosure, points with a value) over BOXES random boxes of POINTS points
    (``form``: "both" the natural and mean-value forms intersected and the mean-value form alone, "natural", or
    "affine" all three intersected and the affine form alone)."""
    args = [a] if rb is None else [a, b]
    f = ca.Function("op", [ca.vertcat(*args)], [expr])
    F = IntervalFunction(f, affine=form == "affine")
    fmap = f.map(POINTS)
    rng = np.random.default_rng(seed)
    bad = checked = 0
    for _ in range(BOXES):
        sides = [_draw_side(rng, ra, sa)] + ([] if rb is None else [_draw_side(rng, rb, sb)])
        lo = np.array([s[0] for s in sides])
        hi = np.array([s[1] for s in sides])
        pts = np.stack([_points(rng, lo[0], hi[0], sa)] + ([] if rb is None else [_points(rng, lo[1], hi[1], sb)]))
        rng.shuffle(pts[-1, 2:])  # pair the first argument's set points with random values of the second
        pts[-1, :2] = lo[-1], hi[-1]
        with np.errstate(all="ignore"):
            v = np.asarray(fmap(pts)).ravel()
        keep = ~np.isnan(v)
        encl = []
        if form in ("both", "natural"):
            e = F.enclose([(lo, hi)], form)
            encl.append((e.lower[0][0], e.upper[0][0]))
        if form == "affine":  # the three forms intersected, and the affine form alone
            for how in ("both", "affine"):
                e = F.enclose([(lo, hi)], how)
                encl.append((e.lower[0][0], e.upper[0][0]))
        if form == "both":
            cen = F.centred_form([(lo, hi)])  # the mean-value form alone, wherever the module would use it
            if cen is not None:
                encl.append(bounds(cen[0][0]))
        slack = 4 * EPS * np.abs(v[keep]) + 1e-300
        for low, up in encl:
            bad += int(np.sum((v[keep] < low - slack) | (v[keep] > up + slack)))
        checked += int(keep.sum())
    return bad, checked


@pytest.mark.parametrize("name", list(CASES))
def test_every_operation_encloses_its_values_across_its_jumps_and_kinks(name: str) -> None:
    """CasADi's value at 100,000 points of 200 boxes drawn across the operation's set lies inside the
    enclosure (both forms intersected) and inside the mean-value form alone wherever it is used."""
    expr, ra, rb, sa, sb = CASES[name]
    bad, n = _violations(expr, ra, rb, sa, sb)
    assert n > 0.5 * BOXES * POINTS and bad == 0


@pytest.mark.parametrize("name", [k for k in CASES if k not in ("atan2 of a lifted fmax",)])
def test_every_operation_encloses_its_values_beside_a_lifted_sign(name: str) -> None:
    """The same with a sign beside the operation, so that the function's mean-value form is its lifting's."""
    expr, ra, rb, sa, sb = CASES[name]
    bad, n = _violations(expr + 0.25 * ca.sign(a - 0.01), ra, rb, sa, sb, seed=1)
    assert n > 0.5 * BOXES * POINTS and bad == 0


def test_every_operation_casadi_can_emit_has_a_rule_and_every_enclosed_one_a_case() -> None:
    """Each OP_ code of CasADi has a rule (an enclosure or a refusal with a reason), and each operation that is
    enclosed is tried here, in an expression that really contains it."""
    codes = {getattr(ca, k) for k in dir(ca) if k.startswith("OP_")}
    assert codes <= set(operations.RULES)
    names = {getattr(ca, k): k[3:].lower() for k in dir(ca) if k.startswith("OP_")}
    enclosed = {names[op] for op, r in operations.RULES.items() if r.kind != "refused"} - {"const", "input", "output"}
    seen = set()
    for expr, _, rb, _, _ in CASES.values():
        f = ca.Function("op", [a] if rb is None else [a, b], [expr])
        seen |= {names[f.instruction_id(k)] for k in range(f.n_instructions())}
    assert enclosed - NOT_EMITTED <= seen, enclosed - NOT_EMITTED - seen
    for r in operations.RULES.values():
        assert r.kind in ("smooth", "guarded", "lifted", "natural", "refused")
        assert r.kind not in ("guarded", "refused") or r.where, r.name


@pytest.mark.parametrize("op", ["atan2", "sqrt", "tan", "div"])
def test_the_check_objects_when_a_guard_is_switched_off(op: str, monkeypatch) -> None:
    """With atan2's guard removed, the mean-value form is used across its cut, and the same check finds points
    outside the enclosure (the jump of 2 pi, with a bounded derivative).  sqrt's, tan's and the quotient's slopes
    are unbounded at their sets, so their derivative's own enclosure is infinite there and the enclosure still
    holds without the guard: for them the guard is a second line of defence, which the check confirms."""
    code = getattr(ca, f"OP_{op.upper()}")
    monkeypatch.delitem(operations.GUARDED, code)
    expr, ra, rb, sa, sb = CASES[op]
    bad, _ = _violations(expr, ra, rb, sa, sb)
    if op == "atan2":
        assert bad > 100
    else:
        assert bad == 0  # the derivative's own enclosure is unbounded there: the guard is a second line


def test_a_lifted_functions_guards_test_its_liftings_arguments() -> None:
    """y = fmax(a, 0.1) is >= 0.1 on the box, so atan2(y, b) keeps off its cut there; but the lifting's
    0.1 + tau (a - 0.1), for tau in [0, 1], reaches below 0, where the mean-value theorem for the lifting at a
    fixed tau crosses the cut: the natural pass reports atan2, which a pass of the function itself does not."""
    f = ca.Function("op", [ca.vertcat(a, b)], [ca.atan2(ca.fmax(a, 0.1), b)])
    F = IntervalFunction(f)
    box = [(np.array([-0.9, -1.1]), np.array([0.5, -0.9]))]
    hazards: set[int] = set()
    F.program.run(F._balls(box), None, hazards)
    assert not hazards and F.natural_pass(box).hazards == {ca.OP_ATAN2}
    assert F.enclose(box).withheld == ("atan2",)


def test_the_issues_atan2_box_and_its_certified_maximum() -> None:
    """atan2 over y in [-0.02, 0.0026], x in [-1, -0.95] reaches 3.1406 at (0.001, -0.97): the enclosure holds
    it and says the mean-value form was withheld; the branch and bound's bound is at least that value and its
    assumptions name atan2 and the boxes it enclosed in the natural form alone."""
    from assc_verify.certify.bnb import maximise

    x = ca.SX.sym("x", 2)
    f = ca.Function("angle", [x], [ca.atan2(x[1], x[0])])
    lo, hi = np.array([-1.0, -0.02]), np.array([-0.95, 0.0026])
    e = IntervalFunction(f).enclose([(lo, hi)])
    value = float(f([-0.97, 0.001]))
    assert e.lower[0][0] <= value <= e.upper[0][0] and e.withheld == ("atan2",) and e.form == "natural"
    r = maximise(f, lo, hi, max_boxes=200)
    assert r.bound >= math.pi - 1e-12 >= value
    (use,) = r.operations
    assert use.operation == "atan2" and use.natural_boxes >= 1 and "branch cut" in use.enclosure


def test_a_signs_values_are_enumerated_and_give_the_exact_hull() -> None:
    """Over b in [-0.5, 1] the sign takes -1, 0 and 1.  (sign(b) - 0.8)^2 + a takes 3.24, 0.64 and 0.04 (plus a
    in [0, 1e-3]): the lifted centred form enumerates the three values, so its lower bound is 0.04, where the sign
    carried as an interval would give (sign - 0.8)^2 down to 0.  sign(b)^2 + a is a at b = 0 exactly and 1 + a
    elsewhere: the enclosure holds the value at b = 0, which a missed case would drop."""
    box = [(np.array([0.0, -0.5]), np.array([1e-3, 1.0]))]
    shifted = ca.Function("s", [ca.vertcat(a, b)], [(ca.sign(b) - 0.8) ** 2 + a])
    e = IntervalFunction(shifted).enclose(box, "centred")
    assert 0.04 - 1e-6 <= e.lower[0][0] <= 0.04 and 3.241 <= e.upper[0][0] <= 3.241 + 1e-6
    square = ca.Function("q", [ca.vertcat(a, b)], [ca.sign(b) ** 2 + a])
    e = IntervalFunction(square).enclose(box, "centred")
    assert e.lower[0][0] <= float(square([5e-4, 0.0])) <= e.upper[0][0] and e.upper[0][0] >= 1.001


def test_past_eighty_one_cases_the_signs_are_carried_as_intervals() -> None:
    """Four undecided signs give 3^4 = 81 cases, each a centre; a fifth (243 cases) carries them all as
    intervals: one centre (MAX_SIGN_CASES)."""
    x = ca.SX.sym("x", 5)
    for k, cases in ((4, 81), (5, 1)):
        expr = ca.cos(x[0])
        for i in range(k):
            expr = expr * ca.sign(x[i])  # k sign instructions, in a product (no affine shortcut)
        F = IntervalFunction(ca.Function("signs", [x], [expr]))
        mv = F.mean_value([(np.full(5, -1.0), np.full(5, 1.0))])
        assert mv is not None and len(mv.centres) == cases, k


def test_the_sign_slopes_are_built_where_the_function_is_affine_in_its_signs() -> None:
    """A Coulomb-like term (affine in its sign) gets the shortcut of the sign slopes; a function with only an
    fmax (no sign) and one with a product of two signs (not affine) do not."""
    coulomb = IntervalFunction(ca.Function("c", [ca.vertcat(a, b)], [0.3 * ca.sign(b) + a * b]))
    clip = IntervalFunction(ca.Function("m", [ca.vertcat(a, b)], [ca.fmax(a, b) * b]))
    product = IntervalFunction(ca.Function("p", [ca.vertcat(a, b)], [ca.sign(a) * ca.sign(b - 1) + a]))
    assert coulomb.sign_slopes is not None and clip.sign_slopes is None and product.sign_slopes is None
    assert clip.has_centred_form and product.has_centred_form


def test_a_certificates_operations_are_counted_merged_and_described() -> None:
    """operations_used counts each operation's instructions (two sines, one atan2), merges one operation met in
    two functions into one entry with one sentence, and says on how many boxes the natural form alone was used;
    merge_operations keeps every operation of every part and adds their boxes."""
    x = ca.SX.sym("x", 2)
    F1 = IntervalFunction(ca.Function("f1", [x], [ca.sin(x[0]) + ca.sin(x[1]) * ca.atan2(x[1], x[0])]))
    F2 = IntervalFunction(ca.Function("f2", [x], [ca.sin(x[0] * x[1])]))
    F1.enclose([(np.array([-1.0, -0.1]), np.array([-0.5, 0.1]))])  # meets atan2's cut: natural alone
    uses = {u.operation: u for u in operations_used([F1, F2])}
    assert uses["sin"].instructions == 3 and uses["atan2"].instructions == 1 and uses["mul"].instructions == 2
    assert uses["sin"].enclosure == operations.RULES[ca.OP_SIN].enclosure
    assert uses["atan2"].natural_boxes == 1 and uses["sin"].natural_boxes == 0
    text = describe_operations(list(uses.values()))
    assert "atan2 (natural form alone on 1 boxes)" in text and "sin (natural form" not in text
    merged = {u.operation: u for u in merge_operations([F1.operations(), F2.operations(), F1.operations()])}
    assert set(merged) == {"add", "atan2", "mul", "sin"} and merged["atan2"].natural_boxes == 2


SAME_ARGUMENT = {  # a binary operation of one work entry with itself: only x * x is a square
    "x / x": a / a,
    "x - x": (a + 0.5) - (a + 0.5),
    "atan2(x, x)": ca.atan2(a + 2.0, a + 2.0),
    "x ** x": (a + 2.0) ** (a + 2.0),
    "fmin(x, x)": ca.fmin(ca.sin(a), ca.sin(a)),
}


@pytest.mark.parametrize("name", list(SAME_ARGUMENT))
def test_an_operation_of_one_entry_with_itself_is_not_taken_for_a_square(name: str) -> None:
    """CasADi's value of x / x, x - x, atan2(x, x), x ** x and fmin(x, x) (one work entry twice) at 100,000
    points of boxes across 0 lies inside the enclosure: the square's shortcut is for a product alone."""
    bad, n = _violations(SAME_ARGUMENT[name], [(-0.5, 0.5)], None, (0.0,), ())
    assert n > 0.5 * BOXES * POINTS and bad == 0


def test_a_decided_fmax_or_fmin_is_its_argument_in_the_lifting() -> None:
    """fmax(a, b) with a < b on the whole box is b, and fmin(b, a) is a: their selectors are exact (0, the second
    argument), so the lifted centred form of fmax(a, b) * a (and fmin(b, a) * a) is the mean-value form of a * b,
    width 0.15 here, where an undecided selector in [0, 1] would widen it to 0.2 or more."""
    box = [(np.array([0.0, 0.5]), np.array([0.1, 1.0]))]
    x = ca.vertcat(a, b)
    plain = IntervalFunction(ca.Function("ab", [x], [a * b])).enclose(box, "centred").width()[0]
    for expr in (ca.fmax(a, b) * a, ca.fmin(b, a) * a):  # the second argument selected: b + 0 (a - b)
        e = IntervalFunction(ca.Function("m", [x], [expr])).enclose(box, "centred")
        assert e.width()[0] <= plain + 1e-6, str(expr)  # the rounding of the selector's exact 0 or 1


def test_a_function_of_two_inputs_with_a_sign_has_sound_sign_slopes() -> None:
    """The sign slopes are taken with respect to the selectors (the last input), also for a function of two
    inputs: 0.3 sign(y) + x y at 100,000 points of boxes across y = 0 lies inside its centred enclosure."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("two", [x, y], [0.3 * ca.sign(y) + x * y])
    F = IntervalFunction(f)
    assert F.sign_slopes is not None
    rng = np.random.default_rng(3)
    bad = 0
    for _ in range(BOXES):
        cx, cy = rng.uniform(-2, 2), rng.uniform(-0.05, 0.05)
        hx, hy = rng.uniform(0, 0.5), rng.uniform(0, 0.1)
        e = F.enclose([(np.array([cx - hx]), np.array([cx + hx])), (np.array([cy - hy]), np.array([cy + hy]))])
        px, py = rng.uniform(cx - hx, cx + hx, POINTS), rng.uniform(cy - hy, cy + hy, POINTS)
        v = np.asarray(f.map(POINTS)(px, py)).ravel()
        bad += int(np.sum((v < e.lower[0][0] - 4 * EPS * np.abs(v)) | (v > e.upper[0][0] + 4 * EPS * np.abs(v))))
    assert bad == 0


def test_a_refused_operation_is_named_by_casadi() -> None:
    """fmod has no interval form here: the refusal names it as CasADi does, with its code and the reason."""
    from assc_verify.errors import OptionError

    with pytest.raises(OptionError) as info:
        IntervalFunction(ca.Function("e", [a], [ca.fmod(a, 2.0)]))
    assert f"OP_FMOD ({ca.OP_FMOD})" in str(info.value) and "a jump at every multiple" in str(info.value)


def test_a_searchs_assumptions_count_its_own_boxes_and_name_what_blocks_the_centred_form() -> None:
    """The same IntervalFunction searched twice: each result counts the boxes its own search enclosed in the
    natural form alone (the same number, the searches being the same), not those of the search before it.  A
    function with floor has the natural form only, and its operations say floor is why (not sin)."""
    x = ca.SX.sym("x", 2)
    F = IntervalFunction(ca.Function("angle", [x], [ca.atan2(x[1], x[0])]))
    lo, hi = np.array([-1.0, -0.02]), np.array([-0.95, 0.0026])
    first, second = (maximise(F, lo, hi, max_boxes=50) for _ in range(2))
    (u1,), (u2,) = first.operations, second.operations
    assert u1.natural_boxes == u2.natural_boxes > 0 and F.withheld[ca.OP_ATAN2] == 2 * u1.natural_boxes
    G = IntervalFunction(ca.Function("g", [a], [ca.floor(a) + ca.sin(a)]))
    hows = {u.operation: u.enclosure for u in G.operations()}
    assert hows["sin"] == "natural form only (the function uses floor, which does not lift)" == hows["floor"]


def test_each_decided_selector_is_exact_in_the_lifting(monkeypatch) -> None:
    """fmax and fmin decided on the whole box, with either argument selected: the lifted centred form with the
    selector the module decides is narrower, by at least 0.02 here, than the same form with the selector left
    undecided in [0, 1] (what it must be only where the two arguments' ranges overlap)."""
    from assc_verify.certify import program

    box = [(np.array([0.0, 0.5]), np.array([0.1, 1.0]))]  # a < b everywhere
    x = ca.vertcat(a, b)
    cases = [ca.fmax(a, b) * a, ca.fmax(b, a) * a, ca.fmin(a, b) * a, ca.fmin(b, a) * a]
    decided = [IntervalFunction(ca.Function("m", [x], [e])).enclose(box, "centred").width()[0] for e in cases]
    monkeypatch.setattr(program, "_choice", lambda *args: operations.interval(0.0, 1.0))
    loose = [IntervalFunction(ca.Function("m", [x], [e])).enclose(box, "centred").width()[0] for e in cases]
    assert all(d < w - 0.02 for d, w in zip(decided, loose, strict=True)), (decided, loose)


def test_one_operation_enclosed_two_ways_is_said_both_ways_in_either_order() -> None:
    """sin in a smooth function and in one with floor: the merged assumptions give both sentences, whichever
    function comes first."""
    smooth = IntervalFunction(ca.Function("s", [a], [ca.sin(a)]))
    stepped = IntervalFunction(ca.Function("f", [a], [ca.sin(a) + ca.floor(a)]))
    for functions in ([smooth, stepped], [stepped, smooth]):
        (how,) = [u.enclosure for u in operations_used(functions) if u.operation == "sin"]
        assert "differentiable everywhere" in how and "which does not lift" in how, how
