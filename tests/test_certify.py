"""Certified bounds: interval enclosures of CasADi expressions and the branch and bound over them.

Two independent computations must agree in each test: the interval enclosure (arb balls, operation by operation)
and CasADi's own double-precision evaluation at points of the box (every point value inside the enclosure, up
to the point evaluation's rounding, 4 units in the last place); the branch and bound's certified bracket and a
dense grid of point values (the grid's maximum never above the certified bound).
"""

from __future__ import annotations

import dataclasses
import itertools

import casadi as ca
import numpy as np
import pytest

from assc_verify.certify import interval, operations
from assc_verify.certify.bnb import maximise, minimise
from assc_verify.certify.interval import IntervalFunction
from assc_verify.errors import OptionError

EPS = np.finfo(float).eps
BOXES, POINTS = 200, 500  # 100,000 points per operation

a, b = ca.SX.sym("a"), ca.SX.sym("b")
# each operation the library's expressions use, with the region its arguments are drawn from
OPERATIONS = {
    "add": (a + b, (-3, 3), (-3, 3)),
    "sub": (a - b, (-3, 3), (-3, 3)),
    "mul": (a * b, (-3, 3), (-3, 3)),
    "div": (a / b, (-3, 3), (0.2, 3)),
    "neg": (-a, (-3, 3), None),
    "sq": (a**2, (-3, 3), None),
    "cube": (a**3, (-3, 3), None),
    "inverse square": (a**-2, (0.2, 3), None),
    "pow": (a**b, (0.1, 3), (-2, 2)),
    "sqrt": (ca.sqrt(a), (0.0, 4), None),
    "exp": (ca.exp(a), (-3, 3), None),
    "log": (ca.log(a), (0.05, 4), None),
    "sin": (ca.sin(a), (-7, 7), None),
    "cos": (ca.cos(a), (-7, 7), None),
    "tan": (ca.tan(a), (-1.4, 1.4), None),
    "tanh": (ca.tanh(a), (-4, 4), None),
    "asin": (ca.asin(a), (-0.99, 0.99), None),
    "acos": (ca.acos(a), (-0.99, 0.99), None),
    "atan": (ca.atan(a), (-5, 5), None),
    "atan2": (ca.atan2(a, b), (-3, 3), (0.1, 3)),
    "atan2 left half": (ca.atan2(a, b), (0.1, 3), (-3, 3)),
    "fabs": (ca.fabs(a), (-3, 3), None),
    "sign": (ca.sign(a), (-3, 3), None),
    "floor": (ca.floor(a), (-3, 3), None),
    "fmin": (ca.fmin(a, b), (-3, 3), (-3, 3)),
    "fmax": (ca.fmax(a, b), (-3, 3), (-3, 3)),
    "if_else": (ca.if_else(a < b, a * b, a - b), (-3, 3), (-3, 3)),
    "le": (a <= b, (-3, 3), (-3, 3)),
    "eq": (a == ca.floor(b), (-3, 3), (-3, 3)),
    "and": (ca.logic_and(a > 0, b > 0), (-3, 3), (-3, 3)),
    "or": (ca.logic_or(a > 0, b > 0), (-3, 3), (-3, 3)),
    "not": (ca.logic_not(a > 0), (-3, 3), None),
}


def _violations(expr, ra, rb, seed: int = 0) -> tuple[int, int]:
    """(points outside their box's enclosure, points checked) over BOXES random boxes of POINTS points each."""
    args = [a] if rb is None else [a, b]
    f = ca.Function("op", [ca.vertcat(*args)], [expr])
    F = IntervalFunction(f)
    fmap = f.map(POINTS)
    rng = np.random.default_rng(seed)
    bad = 0
    for _ in range(BOXES):
        lo, hi = [], []
        for r in (ra, rb) if rb is not None else (ra,):
            u = np.sort(rng.uniform(*r, size=2))
            if rng.random() < 0.1:  # some degenerate (point) boxes
                u[1] = u[0]
            lo.append(u[0])
            hi.append(u[1])
        lo, hi = np.array(lo), np.array(hi)
        e = F.enclose([(lo, hi)])
        pts = lo[:, None] + (hi - lo)[:, None] * rng.random((lo.size, POINTS))
        pts[:, 0], pts[:, 1] = lo, hi  # the corners too
        v = np.asarray(fmap(pts)).ravel()
        slack = 4 * EPS * np.abs(v) + 1e-300
        bad += int(np.sum((v < e.lower[0][0] - slack) | (v > e.upper[0][0] + slack)))
    return bad, BOXES * POINTS


@pytest.mark.parametrize("name", list(OPERATIONS))
def test_every_operation_encloses_its_point_values(name: str) -> None:
    """CasADi's double-precision value at 100,000 points of 200 random boxes (corners and point boxes among them)
    lies inside the interval enclosure of the box, for every operation the library's expressions use."""
    expr, ra, rb = OPERATIONS[name]
    bad, n = _violations(expr, ra, rb)
    assert n == 100_000 and bad == 0


def test_the_containment_check_objects_to_a_wrong_operation(monkeypatch) -> None:
    """An interval sine that computes the cosine is caught by the same check."""
    monkeypatch.setitem(operations.UNARY, ca.OP_SIN, lambda x: x.cos())
    bad, _ = _violations(ca.sin(a), (-3, 3), None)
    assert bad > 1000


def _paper_coriolis() -> ca.Function:
    from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel
    from assc_verify.robots.scorbot.params import PaperParameters

    C = SymbolicPaperModel().function("C")
    x = ca.SX.sym("x", 6)
    return ca.Function("C", [x], [ca.vec(C(x[:3], x[3:], ca.DM(PaperParameters().as_vector())))])


def test_the_natural_form_overestimates_at_first_order_and_the_centred_form_at_second() -> None:
    """C(phi, dphi)[0, 0] of eq. (18) over cubes of half-width h around one state: the enclosure's width minus the
    range of the point values at the cube's 3^6 grid (a lower bound of the true range) halves with h for the
    natural form and quarters with h for the centred form (ratios within 1.8-2.6 and 3.5-4.5 from h = 5e-3 to
    2.5e-3)."""
    f = _paper_coriolis()
    F = IntervalFunction(f)
    assert F.smooth
    c = np.array([0.3, 0.8, -0.4, 0.5, -0.3, 0.7])
    fmap = f.map(3**6)

    def excess(h: float, form: str) -> float:
        g = np.linspace(-h, h, 3)
        pts = np.array(list(itertools.product(*[g + ci for ci in c]))).T
        v = np.asarray(fmap(pts))[0]
        return float(F.enclose([(c - h, c + h)], form).width()[0] - (v.max() - v.min()))

    nat = excess(5e-3, "natural") / excess(2.5e-3, "natural")
    cen = excess(5e-3, "centred") / excess(2.5e-3, "centred")
    assert 1.8 < nat < 2.6 and 3.5 < cen < 4.5


def test_branch_and_bound_brackets_a_known_supremum_and_infimum() -> None:
    """sin(x) cos(y) over [-2, 2]^2: supremum 1 at (pi/2, 0), infimum -1; both bracketed to 1 %."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.sin(x[0]) * ca.cos(x[1])])
    hi = maximise(f, [-2, -2], [2, 2])
    lo = minimise(f, [-2, -2], [2, 2])
    assert hi.converged and hi.found <= 1.0 <= hi.bound and hi.gap <= 0.01
    assert lo.converged and lo.bound <= -1.0 <= lo.found and lo.gap <= 0.01
    assert abs(hi.argbest[0] - np.pi / 2) < 0.2 and hi.boxes < 200


def test_the_certified_bracket_of_the_papers_inertia_contains_every_grid_value() -> None:
    """M[0, 0] of eq. (18) (the base's inertia, a function of phi2 and phi3) over the joint box the cross-check
    uses: the certified supremum is at least the largest of 41^3 grid values (CasADi, doubles), the certified
    infimum at most the smallest, and both brackets close to 1 %."""
    from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel
    from assc_verify.robots.scorbot.params import PaperParameters

    M = SymbolicPaperModel().function("M")
    x = ca.SX.sym("x", 3)
    f = ca.Function("M", [x], [ca.vec(M(x, ca.DM.zeros(3), ca.DM(PaperParameters().as_vector())))])
    lo, hi = np.array([-2.6, -0.5, -2.0]), np.array([2.6, 2.2, 1.0])
    top, bottom = maximise(f, lo, hi), minimise(f, lo, hi)
    axes = [np.linspace(a, b, 41) for a, b in zip(lo, hi, strict=True)]
    pts = np.array(list(itertools.product(*axes))).T
    v = np.asarray(f.map(pts.shape[1])(pts))[0]
    assert top.converged and bottom.converged and top.gap <= 0.01 and bottom.gap <= 0.01
    assert v.max() <= top.bound and top.found <= top.bound
    assert bottom.bound <= v.min() and bottom.bound <= bottom.found


def test_a_box_budget_that_runs_out_says_so_and_the_bound_still_holds() -> None:
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.sin(x[0]) * ca.cos(x[1])])
    res = maximise(f, [-2, -2], [2, 2], rtol=1e-9, max_boxes=5)
    assert not res.converged and res.boxes <= 6 and res.bound >= 1.0 and res.open_boxes > 0


def test_a_threshold_stops_the_search_once_the_sign_is_known() -> None:
    """Two computations of the sign of a supremum: the closed form (sup of -(x - 0.3)^2 - y^2 - 0.1 over [-1, 1]^2
    is -0.1; sup of sin(x) cos(y) is 1) and the branch and bound with decide = 0, which stops as soon as its bound
    is below 0 or a point above it, in fewer boxes than closing the gap to 1e-6 takes, and still brackets the
    supremum."""
    from assc_verify.certify.bnb import branch_and_bound

    x = ca.SX.sym("x", 2)
    F = IntervalFunction(ca.Function("f", [x], [-((x[0] - 0.3) ** 2) - x[1] ** 2 - 0.1]))

    def box_bound(a, b):
        return float(F.enclose([(a, b)]).upper[0][0])

    def point(p):
        return -((p[0] - 0.3) ** 2) - p[1] ** 2 - 0.1

    neg = branch_and_bound(box_bound, point, [-1, -1], [1, 1], rtol=1e-6, decide=0.0)
    full = branch_and_bound(box_bound, point, [-1, -1], [1, 1], rtol=1e-6)
    assert neg.converged and neg.found <= -0.1 <= neg.bound < 0 and neg.boxes < full.boxes
    pos = maximise(ca.Function("g", [x], [ca.sin(x[0]) * ca.cos(x[1])]), [-2, -2], [2, 2], rtol=1e-9)
    quick = branch_and_bound(lambda a, b: box_bound(a, b) + 2.0, lambda p: 0.5, [-1, -1], [1, 1], decide=0.0)
    assert quick.converged and quick.found == 0.5 and quick.boxes == 1 and pos.found <= 1.0 <= pos.bound
    with pytest.raises(OptionError) as info:
        branch_and_bound(box_bound, point, [-1, -1], [1, 1], decide=float("nan"))
    assert info.value.option == "decide"


def test_the_slopes_bound_the_jacobian_at_every_point_of_the_box() -> None:
    """Two computations of |df_r/dx_j|: the enclosure's slopes (the mean-value form's Jacobian on arb balls)
    and CasADi's Jacobian in doubles at 2,000 random points of each of 50 random boxes of a three-output
    trigonometric function: no point's derivative is above its slope (up to 4 ulp of rounding)."""
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(ca.sin(x[0]) * ca.cos(x[1] - x[2]), x[0] * x[1] ** 2 + ca.exp(0.3 * x[2]), ca.cos(x[0] + x[1]))
    F = IntervalFunction(ca.Function("f", [x], [y]))
    J = ca.Function("J", [x], [ca.jacobian(y, x)]).map(2000)
    rng = np.random.default_rng(11)
    for _ in range(50):
        c, h = rng.uniform(-2, 2, 3), 10.0 ** rng.uniform(-3, 0, 3)
        e = F.enclose([(c - h, c + h)])
        assert e.slopes is not None and e.slopes.shape == (3, 3)
        pts = c[:, None] + h[:, None] * rng.uniform(-1, 1, (3, 2000))
        jac = np.abs(np.asarray(J(pts))).reshape(3, 2000, 3)  # rows, points, columns (map stacks 3x3 blocks)
        assert np.all(jac.max(axis=1) <= e.slopes * (1 + 4 * EPS) + 1e-300)


def test_splitting_by_smear_needs_fewer_boxes_than_by_width_and_both_hold() -> None:
    """Two computations of sup sin(8 x0) (1 + 1e-3 (cos 3 x1 + cos 3 x2 + cos 3 x3)) over [0, 1]^4 (1.003, from the
    closed form, at x0 = pi / 16 and x1 = x2 = x3 = 0) by the branch and bound: splitting the side of the largest
    smear (|df/dx_i| bounded over the box times its width) and splitting the widest side (the smear withheld).
    Both brackets hold the supremum; the smear splits the three sides along which f hardly moves less often, and
    closes the gap to 1e-3 in under two thirds of the boxes (39 against 67 when written).  A smear of the wrong
    shape is not used (the widest side is split, box for box as without one)."""
    from assc_verify.certify.bnb import branch_and_bound

    x = ca.SX.sym("x", 4)
    y = ca.sin(8 * x[0]) * (1 + 1e-3 * ca.sum1(ca.cos(3 * x[1:])))
    F, f = IntervalFunction(ca.Function("f", [x], [y])), ca.Function("f", [x], [y])
    exact = 1.003

    def point(p):
        return float(f(p))

    def with_smear(a, b):
        e = F.enclose([(a, b)])
        return float(e.upper[0][0]), None, e.slopes[0] * (b - a)

    def bad_shape(a, b):
        return float(F.enclose([(a, b)]).upper[0][0]), None, np.ones(5)

    lo, hi = np.zeros(4), np.ones(4)
    smear = branch_and_bound(with_smear, point, lo, hi, rtol=1e-3)
    width = branch_and_bound(lambda a, b: float(F.enclose([(a, b)]).upper[0][0]), point, lo, hi, rtol=1e-3)
    odd = branch_and_bound(bad_shape, point, lo, hi, rtol=1e-3)
    for r in (smear, width, odd):
        assert r.converged and r.found <= exact <= r.bound
    assert smear.boxes < 2 * width.boxes / 3 and odd.boxes == width.boxes


def test_a_half_keeps_its_parents_bound_and_the_trace_only_tightens() -> None:
    """A box bound that is sound but not inclusion-isotone (the exact supremum of sin(x) on the box plus a slack
    that grows as the box shrinks, 0.01 / width, as a centred form's can on a small box far from its midpoint's
    value): each half keeps its parent's bound where its own is worse, so the certified bound never rises above
    the first box's, and the trace of the bracket only tightens.  Against the closed form: every bound holds
    sup sin = 1 on [0, 3]."""
    from assc_verify.certify.bnb import branch_and_bound

    def exact_sup(a: float, b: float) -> float:
        return 1.0 if a <= np.pi / 2 <= b else max(np.sin(a), np.sin(b))

    def box_bound(a, b):
        return exact_sup(a[0], b[0]) + min(0.01 / max(b[0] - a[0], 1e-12), 10.0)

    res = branch_and_bound(box_bound, lambda p: float(np.sin(p[0])), [0.0], [3.0], rtol=1e-6, max_boxes=200)
    first = box_bound(np.array([0.0]), np.array([3.0]))
    bounds = [t[3] for t in res.trace]
    assert res.bound <= first and res.found <= 1.0 <= res.bound
    assert all(b1 >= b2 for b1, b2 in zip(bounds, bounds[1:], strict=False)) and len(res.trace) >= 8
    assert [t[0] for t in res.trace[:4]] == [1, 3, 5, 9] and res.trace[-1][0] == res.boxes


def test_the_progress_bar_shows_the_bracket_of_the_trace(capsys) -> None:  # type: ignore[no-untyped-def]
    """The progress bar on stderr gives the bracket as the search goes: the last one it shows is the trace's
    last before the end (to 5 digits), and it holds the closed-form supremum of sin(x) cos(y), 1."""
    import re

    x = ca.SX.sym("x", 2)
    res = maximise(ca.Function("f", [x], [ca.sin(x[0]) * ca.cos(x[1])]), [-2, -2], [2, 2], rtol=1e-4, progress=True)
    shown = re.findall(r"\[([-0-9.e]+), ([-0-9.e]+)\]", capsys.readouterr().err)
    assert shown and len(res.trace) >= 3
    lo, hi = (float(v) for v in shown[-1])
    _, _, found, bound = res.trace[-2]
    assert (lo, hi) == (float(f"{found:.5g}"), float(f"{bound:.5g}")) and lo <= 1.0 <= hi


def test_a_monotone_side_is_fixed_at_its_end_and_the_bracket_still_holds() -> None:
    """Two computations of sup exp(x) + sin(3 y) over [0, 1] x [-2, 2] (e + 1, the closed form, at x = 1): the
    branch and bound with the monotone side fixed at its end (the Jacobian's enclosure in x is positive on
    every box) and without; both brackets hold e + 1 and the first closes the gap to 1e-6 in under half the
    boxes.  With a condition that the end fails (sup x over [0, 2] with 2 - x >= 1 is 1, at x = 1; the face
    x = 2 is outside the set) the bracket holds 1.  The reduction is refused for a function with a sign, where
    it would be wrong (x - sign(x - 0.5) rises on each piece and drops by 2 at 0.5: its supremum, 1.5 as
    x -> 0.5 from below, is not at the end x = 1, where it is 0; a dense grid's largest value is below the
    bound)."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.exp(x[0]) + ca.sin(3 * x[1])])
    exact = np.e + 1
    fixed = maximise(f, [0, -2], [1, 2], rtol=1e-6)
    split = maximise(f, [0, -2], [1, 2], rtol=1e-6, monotone=False)
    for r in (fixed, split):
        assert r.converged and r.found <= exact <= r.bound
    assert fixed.boxes < split.boxes / 2
    y = ca.SX.sym("y", 1)
    capped = maximise(ca.Function("g", [y], [ca.vertcat(y[0], 2 - y[0])]), [0], [2], outside=[(1, 1.0)], rtol=1e-6)
    assert capped.found <= 1.0 <= capped.bound and np.isfinite(capped.bound)
    jump = ca.Function("h", [y], [y[0] - ca.sign(y[0] - 0.5)])
    grid = np.linspace(0, 1, 100_001)
    top = float(np.max(grid - np.sign(grid - 0.5)))
    res = maximise(jump, [0], [1], rtol=1e-3, max_boxes=2000)
    assert top > 1.49 and res.bound >= top


def test_the_search_outside_a_ball_brackets_the_supremum_on_its_boundary() -> None:
    """Two computations of an extremum outside the unit disc in [-2, 2]^2: the closed form (the supremum of
    -(x^2 + y^2) and the infimum of x^2 + y^2 are -1 and 1, on the circle) and maximise / minimise with
    outside=[(1, 1.0)] (entry 1 is the norm).  Both brackets hold their value; every found point lies outside the
    disc; without the condition the supremum is 0, at the origin."""
    x = ca.SX.sym("x", 2)
    r2 = x[0] ** 2 + x[1] ** 2
    neg = ca.Function("neg", [x], [ca.vertcat(-r2, ca.sqrt(r2))])
    pos = ca.Function("pos", [x], [ca.vertcat(r2, ca.sqrt(r2))])
    top = maximise(neg, [-2, -2], [2, 2], outside=[(1, 1.0)], rtol=1e-3)
    bottom = minimise(pos, [-2, -2], [2, 2], outside=[(1, 1.0)], rtol=1e-3)
    assert top.found <= -1.0 <= top.bound and bottom.bound <= 1.0 <= bottom.found
    assert np.linalg.norm(top.argbest) >= 1.0 and np.linalg.norm(bottom.argbest) >= 1.0
    assert maximise(neg, [-2, -2], [2, 2], rtol=1e-3).bound >= 0.0 > top.bound
    with pytest.raises(OptionError):
        maximise(neg, [-2, -2], [2, 2], outside=[(2, 1.0)])


def test_bad_inputs_are_refused_by_name() -> None:
    x, y = ca.SX.sym("x", 2), ca.SX.sym("y")
    two = ca.Function("two", [x, y], [x[0] * y])
    one = ca.Function("one", [x], [ca.vertcat(x[0], x[1])])
    cases = {
        "two inputs": (lambda: maximise(two, [0, 0], [1, 1]), "function"),
        "index": (lambda: maximise(one, [0, 0], [1, 1], index=2), "index"),
        "lower > upper": (lambda: maximise(one, [1, 0], [0, 1]), "box"),
        "a non-finite side": (lambda: maximise(one, [0, 0], [np.inf, 1]), "box"),
        "an MX function": (lambda: IntervalFunction(ca.Function("m", [ca.MX.sym("m")], [ca.MX.sym("m") * 0])), ""),
        "an unsupported operation": (lambda: IntervalFunction(ca.Function("e", [y], [ca.fmod(y, 2.0)])), "function"),
        "a form": (lambda: IntervalFunction(one).enclose([([0, 0], [1, 1])], "taylor"), "form"),
        "centred of a function that does not lift": (
            lambda: IntervalFunction(ca.Function("s", [y], [ca.floor(y)])).enclose([([0], [1])], "centred"),
            "form",
        ),
    }
    for what, (call, option) in cases.items():
        with pytest.raises((OptionError, RuntimeError)) as info:
            call()
        if option:
            assert isinstance(info.value, OptionError) and info.value.option == option, what


def test_certified_property1_brackets_the_grid_and_ipopt_values_of_the_paper() -> None:
    """Two computations of Property 1's constants of eq. (18) over the manual's joint box: the report's grid
    refined by IPOPT (found values) and the branch and bound on interval matrices (certified brackets).  Each
    found value lies inside its bracket, and each bracket but c_C's (first order in five dimensions, 2,000 boxes)
    is closed to 1 %."""
    from assc_verify.certify.property1 import certify_property1
    from assc_verify.robots.scorbot.bounds import property1_bounds
    from assc_verify.robots.scorbot.params import JointLimits
    from assc_verify.robots.scorbot.robot import scorbot

    lim = JointLimits()
    cert = certify_property1(scorbot(), lim.lower, lim.upper, coriolis_boxes=2000)
    grid = property1_bounds()
    assert cert.c_C is not None and grid.c_C.value <= cert.c_C.bound and cert.c_C.found <= cert.c_C.bound
    assert cert.m_min.converged and cert.m_max.converged and cert.b_G.converged
    assert cert.m_min.bound <= grid.m_min.value and cert.m_min.bound <= cert.m_min.found
    assert grid.m_max.value <= cert.m_max.bound and cert.m_max.found <= cert.m_max.bound
    assert grid.b_G.value <= cert.b_G.bound and cert.b_G.found <= cert.b_G.bound
    assert max(cert.m_min.gap, cert.m_max.gap, cert.b_G.gap) <= 0.01
    assert cert.m_min.bound > 0  # M is proven positive definite over the whole box


def test_the_unfolding_bounds_c_c_over_the_joints_alone() -> None:
    """c_C's bound without the sphere's angles, ||C(phi, u)|| <= ||[C(phi, e_1) ... C(phi, e_n)]||_2, on eq. (18)
    over the manual's joint box, against samples (two computations: the certified bound in arb balls, LAPACK's
    singular values in doubles).  (1) The identity it rests on, C(phi, u) = sum_k u_k C(phi, e_k), at 200 random
    states to 1e-12 of C's scale.  (2) ||C(phi, u)||_2 at 20,000 random angles and unit rates, and ||U(phi)||_2
    at 2,000 angles, each at most the certified bound.  (3) The bound is within 0.2 % of the unfolding's found
    value (about 1,200 boxes), below the sphere search's own bound, and c_C's bracket keeps the sphere's found
    value with it; the grid's searched c_C lies inside."""
    from assc_verify.certify.property1 import certify_property1, coriolis_unfolding
    from assc_verify.robots.scorbot.bounds import property1_bounds
    from assc_verify.robots.scorbot.params import JointLimits
    from assc_verify.robots.scorbot.robot import scorbot

    robot, lim = scorbot(), JointLimits()
    n, T = robot.n, robot.angle_map.T
    cert = certify_property1(robot, lim.lower, lim.upper, rtol=0.002, max_boxes=300, coriolis_boxes=2000)
    c, u, sphere = cert.c_C, cert.c_C_unfolded, cert.c_C_sphere
    assert c is not None and u is not None and sphere is not None
    assert u.converged and u.gap <= 0.002 and u.bound < sphere.bound and c.bound == u.bound
    assert c.found == sphere.found and c.found <= c.bound and property1_bounds().c_C.value <= c.bound
    rng = np.random.default_rng(8)
    q = rng.uniform(lim.lower, lim.upper, (20_000, n))
    rates = rng.normal(size=(20_000, n))
    rates /= np.linalg.norm(rates, axis=1, keepdims=True)
    phi, v = ca.SX.sym("phi", n), ca.SX.sym("v", n)
    theta = ca.DM(np.asarray(robot.dynamics.nominal, dtype=float))
    f_C = ca.Function("C", [phi, v], [robot.dynamics.casadi_terms(phi, v, theta).C]).map(20_000)
    Cs = np.asarray(f_C((q @ T.T).T, rates.T)).reshape(n, 20_000, n).transpose(1, 0, 2)  # (samples, rows, cols)
    assert np.linalg.norm(Cs, ord=2, axis=(1, 2)).max() <= c.bound
    f1 = ca.Function("C1", [phi, v], [robot.dynamics.casadi_terms(phi, v, theta).C])
    for i in range(200):
        ph = T @ q[i]
        whole = np.asarray(f1(ph, rates[i]))
        parts = sum(rates[i, k] * np.asarray(f1(ph, np.eye(n)[k])) for k in range(n))
        assert np.abs(whole - parts).max() <= 1e-12 * max(np.abs(whole).max(), 1e-3)
    f_U = coriolis_unfolding(robot)
    for i in range(2000):
        U = np.asarray(f_U(q[i])).reshape(n, n * n, order="F")
        assert np.linalg.svd(U, compute_uv=False)[0] <= u.bound


def test_the_unfolding_is_refused_for_a_c_that_is_not_linear_in_the_rate() -> None:
    """linear_in_rate fed C's that are not linear objects: diag(v^2) and diag(v + 1); diag(sin(phi) v) passes, and
    so does eq. (18)'s C."""
    from assc_verify.certify.property1 import linear_in_rate
    from assc_verify.robots.scorbot.robot import scorbot

    p, v = ca.SX.sym("p", 2), ca.SX.sym("v", 2)
    assert not linear_in_rate(ca.Function("C", [p, v], [ca.diag(v * v)]))
    assert not linear_in_rate(ca.Function("C", [p, v], [ca.diag(v + 1)]))
    assert linear_in_rate(ca.Function("C", [p, v], [ca.diag(ca.sin(p) * v)]))
    r = scorbot()
    phi, w = ca.SX.sym("phi", 3), ca.SX.sym("w", 3)
    theta = ca.DM(np.asarray(r.dynamics.nominal, dtype=float))
    assert linear_in_rate(ca.Function("C", [phi, w], [r.dynamics.casadi_terms(phi, w, theta).C]))


def test_the_certified_eigenvalue_bounds_hold_and_object_to_an_indefinite_matrix() -> None:
    """certified_lambda_min and _max against LAPACK on 300 random symmetric matrices (bounds on the right side,
    within 1e-12 of the matrix's scale); the positive-definiteness test refuses a matrix with a negative
    eigenvalue."""
    from assc_verify.certify.linalg import _positive_definite, certified_lambda_max, certified_lambda_min

    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 7))
        A = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3)
        A = 0.5 * (A + A.T)
        lam = np.linalg.eigvalsh(A)
        s = np.abs(A).max()
        lo, hi = certified_lambda_min(A), certified_lambda_max(A)
        assert lo <= lam[0] and lam[0] - lo <= 1e-12 * s
        assert hi >= lam[-1] and hi - lam[-1] <= 1e-12 * s
    assert not _positive_definite(np.diag([1.0, -1e-9, 2.0]))
    assert _positive_definite(np.diag([1.0, 1e-9, 2.0]))


def test_the_certified_coriolis_bound_holds_at_random_states_and_rates() -> None:
    """||C(phi, dphi)||_2 / ||dphi|| of eq. (18) by LAPACK at 20,000 random joint angles of the manual's box and
    random rates never exceeds the certified c_C; the certified singular-value bound lies between LAPACK's value
    and 1e-9 above it on 300 random matrices."""
    from assc_verify.certify.linalg import certified_sigma_max
    from assc_verify.certify.property1 import certify_property1
    from assc_verify.robots.scorbot.params import JointLimits
    from assc_verify.robots.scorbot.robot import scorbot

    robot = scorbot()
    lim = JointLimits()
    cert = certify_property1(robot, lim.lower, lim.upper, max_boxes=200, coriolis_boxes=1000)
    rng = np.random.default_rng(3)
    q = lim.lower + (lim.upper - lim.lower) * rng.random((20_000, 3))
    v = rng.normal(size=(20_000, 3))
    phi = q @ robot.angle_map.T.T
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 3)
    fC = ca.Function("C", [x, u], [ca.vec(robot.dynamics.casadi_terms(x, u, ca.DM(robot.dynamics.nominal)).C)])
    C = np.asarray(fC.map(20_000)(phi.T, v.T)).T.reshape(-1, 3, 3, order="F")
    ratio = np.linalg.norm(C, ord=2, axis=(1, 2)) / np.linalg.norm(v, axis=1)
    assert ratio.max() <= cert.c_C.bound and ratio.max() >= 0.5 * cert.c_C.found
    for _ in range(300):
        A = rng.normal(size=(3, 4)) * 10.0 ** rng.uniform(-6, 3)
        s = float(np.linalg.svd(A, compute_uv=False)[0])
        assert s <= certified_sigma_max(A) <= s * (1 + 1e-9)


def test_joints_a_function_does_not_read_are_held_and_the_others_kept() -> None:
    """Eq. (18)'s M does not depend on phi1: the base joint is held at the middle of its range, q2 and q3 keep
    theirs; a function of every entry keeps the whole box."""
    from assc_verify.certify.property1 import _functions, held
    from assc_verify.robots.scorbot.robot import scorbot

    r = scorbot()
    f_M, _ = _functions(r, r.dynamics.casadi_terms)
    lo, hi = held(f_M, np.array([-2.0, -0.5, -1.0]), np.array([2.0, 1.5, 1.0]))
    assert lo[0] == hi[0] == 0.0 and (lo[1], hi[1], lo[2], hi[2]) == (-0.5, 1.5, -1.0, 1.0)
    x = ca.SX.sym("x", 2)
    lo, hi = held(ca.Function("f", [x], [x[0] * x[1]]), np.zeros(2), np.ones(2))
    assert lo.tolist() == [0.0, 0.0] and hi.tolist() == [1.0, 1.0]


LIFTED = {
    "sign": ca.sin(a) * ca.sign(b) + a * b,
    "fmax": ca.fmax(a * a, b) * ca.cos(b),
    "fmin": ca.fmin(a, ca.sin(b)) + b,
    "abs": ca.fabs(a - b) * b + ca.exp(a),
    "all four": ca.sign(a) * 0.3 + ca.fmax(a, 0.0) * ca.fabs(b) - ca.fmin(b, a * b),
}


@pytest.mark.parametrize("name", list(LIFTED))
def test_the_lifted_centred_form_encloses_the_point_values(name: str) -> None:
    """A function with sign, fmax, fmin or abs has a centred form through its lifting; CasADi's double-precision
    values at 100,000 points of 200 random boxes (across the kinks and the sign's jump) lie inside the centred
    enclosure alone (to 4 units in the last place)."""
    f = ca.Function("op", [ca.vertcat(a, b)], [LIFTED[name]])
    F = IntervalFunction(f)
    assert F.program.liftable and F.has_centred_form and F.lifted is not None
    fmap = f.map(POINTS)
    rng = np.random.default_rng(1)
    bad = 0
    for _ in range(BOXES):
        c, h = rng.uniform(-2, 2, 2), rng.uniform(0, 0.6, 2) * (rng.random(2) < 0.9)
        e = F.enclose([(c - h, c + h)], "centred")
        pts = c[:, None] + h[:, None] * rng.uniform(-1, 1, (2, POINTS))
        v = np.asarray(fmap(pts)).ravel()
        slack = 4 * EPS * np.abs(v) + 1e-300
        bad += int(np.sum((v < e.lower[0][0] - slack) | (v > e.upper[0][0] + slack)))
    assert bad == 0


def test_a_lifting_that_ignores_the_sign_is_caught() -> None:
    """The same check objects when the lifted sign is fixed at +1 whatever the box (the jump not enumerated)."""
    f = ca.Function("op", [ca.vertcat(a, b)], [ca.sign(b) * 2.0 + a])
    F = IntervalFunction(f)
    F.sign_slopes = None  # the generic path: one case per enumerated sign value
    original = F.mean_value

    def positive_only(box, natural=None):
        p = F.natural_pass(box)
        return original(box, dataclasses.replace(p, selectors=[interval.arb(1)] * len(p.selectors)))

    F.mean_value = positive_only  # type: ignore[method-assign]
    e = F.enclose([(np.array([0.0, -1.0]), np.array([0.1, 1.0]))], "centred")
    assert e.lower[0][0] > float(np.asarray(f([0.05, -0.5]))[0, 0])  # the point with sign(b) = -1 is left out


def test_the_norm_bound_brackets_the_supremum_of_a_known_vector_function() -> None:
    """sup ||(x0 + x1, x0 x1, sin x1)|| over [0, 1] x [-1, 0.5]: the certified bracket contains a dense grid's
    maximum (401 x 401 points; the grid's maximum is never above the certified bound), closes to 1 %, and keeps a
    paving that covers the box (the leaves' areas add up to the box's, to 1e-12)."""
    from assc_verify.certify.norm import maximise_norm

    x = ca.SX.sym("x", 2)
    f = ca.Function("v", [x], [ca.vertcat(x[0] + x[1], x[0] * x[1], ca.sin(x[1]))])
    lo, hi = np.array([0.0, -1.0]), np.array([1.0, 0.5])
    r = maximise_norm(f, lo, hi, rtol=0.01, keep_leaves=True)
    g = np.stack(np.meshgrid(np.linspace(0, 1, 401), np.linspace(-1, 0.5, 401)), 0).reshape(2, -1)
    top = float(np.linalg.norm(np.asarray(f.map(g.shape[1])(g)), axis=0).max())
    assert r.converged and r.found <= top * (1 + 1e-12) and top <= r.bound and r.gap <= 0.01
    area = sum(float(np.prod(b - a)) for a, b, _ in r.leaves)
    assert abs(area - 1.5) < 1e-12


def test_the_norm_bound_objects_when_its_remainder_term_is_dropped(monkeypatch) -> None:
    """Without the Jacobian's radius term (the remainder of the linearisation), the 'bound' of ||(x^2, y^2)||
    over a wide box falls below a point value: the grid check catches it."""
    from assc_verify.certify import norm

    x = ca.SX.sym("x", 2)
    f = ca.Function("q", [x], [ca.vertcat(x[0] ** 2, x[1] ** 2)])
    F = IntervalFunction(f)
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    honest, _ = norm.norm_box_bound(F, lo, hi)
    monkeypatch.setattr(norm, "_remainder", lambda R, r: 0.0)
    broken, _ = norm.norm_box_bound(F, lo, hi)
    assert honest >= np.sqrt(2) and broken < np.sqrt(2)


def test_a_sum_of_squares_near_zero_keeps_a_finite_square_root() -> None:
    """sqrt(x x + y y) over a box around 0: x x of one entry is a square, and sqrt is taken on its domain, so the
    enclosure is finite and contains the point values (its natural and centred forms intersected)."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("n", [x], [ca.sqrt(x[0] * x[0] + x[1] * x[1])])
    e = IntervalFunction(f).enclose([(np.array([-1e-3, -1e-3]), np.array([1e-3, 2e-3]))], "natural")
    assert np.isfinite(e.lower[0][0]) and e.lower[0][0] <= 0.0 and e.upper[0][0] >= np.hypot(1e-3, 2e-3)


def test_the_api_refuses_bad_arguments_by_type_or_value() -> None:
    """maximise and IntervalFunction on a Python function, a box budget that is a string, NaN or beyond the
    library's limit, an outside radius of NaN, and certify_property1 on a robot's name: each a typed error
    naming the argument (not an AttributeError or TypeError from inside)."""
    from assc_verify.certify.bnb import MAX_BOXES
    from assc_verify.certify.property1 import certify_property1
    from assc_verify.errors import ArgumentTypeError, AsscError, ResourceError

    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(x[0] * x[1], x[0])])
    cases = {
        "maximise(callable)": (lambda: maximise(lambda v: v[0], [0, 0], [1, 1]), "f"),
        "IntervalFunction(callable)": (lambda: IntervalFunction(lambda v: v), "f"),
        "max_boxes='10'": (lambda: maximise(f, [0, 0], [1, 1], max_boxes="10"), "max_boxes"),
        "max_boxes=nan": (lambda: maximise(f, [0, 0], [1, 1], max_boxes=float("nan")), "max_boxes"),
        "max_boxes too many": (lambda: maximise(f, [0, 0], [1, 1], max_boxes=MAX_BOXES + 1), "max_boxes"),
        "outside radius NaN": (lambda: maximise(f, [0, 0], [1, 1], outside=[(1, float("nan"))]), "outside"),
        "rtol='a'": (lambda: maximise(f, [0, 0], [1, 1], rtol="a"), "rtol"),
        "certify_property1('scorbot')": (lambda: certify_property1("scorbot", [0, 0, 0], [1, 1, 1]), "robot"),
    }
    for what, (call, name) in cases.items():
        with pytest.raises(AsscError) as info:
            call()
        e = info.value
        assert (e.name if isinstance(e, ArgumentTypeError) else e.option) == name, what
    with pytest.raises(ResourceError):
        maximise(f, [0, 0], [1, 1], max_boxes=MAX_BOXES + 1)
