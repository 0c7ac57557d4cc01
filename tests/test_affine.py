"""The affine form (:mod:`assc_verify.certify.affine`) and a rigid body's terms written for enclosures.

Two independent computations must agree in each test: the affine enclosure of a box (arb balls, instruction by
instruction) and CasADi's own double-precision value at points of the box (every point value inside, up to the
point evaluation's rounding, 4 units in the last place); a certified bracket and the value at random joint
angles (none outside the bracket); M, C and G of the recursive Newton-Euler pass and of the composite-rigid-body
algorithm with the potential energy's gradient (to 1e-10 relative), and the latter's M and Pinocchio's crba (to
1e-10 kg m^2).
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

from assc_verify.certify import affine
from assc_verify.certify.interval import IntervalFunction
from tests.test_certify import OPERATIONS, _paper_coriolis, a, b
from tests.test_interval_soundness import CASES
from tests.test_interval_soundness import _violations as _violations_across

EPS = np.finfo(float).eps
BOXES, POINTS = 200, 500  # 100,000 points per operation


def _affine_violations(expr, ra, rb, seed: int = 0) -> tuple[int, int]:
    """(points outside their box's affine enclosure, boxes on which the affine form bounded the value) over BOXES
    random boxes of POINTS points each (corners and point boxes among them)."""
    args = [a] if rb is None else [a, b]
    f = ca.Function("op", [ca.vertcat(*args)], [expr])
    F = IntervalFunction(f)
    fmap = f.map(POINTS)
    rng = np.random.default_rng(seed)
    bad = finite = 0
    for _ in range(BOXES):
        lo, hi = [], []
        for r in (ra, rb) if rb is not None else (ra,):
            u = np.sort(rng.uniform(*r, size=2))
            if rng.random() < 0.1:
                u[1] = u[0]
            lo.append(u[0])
            hi.append(u[1])
        lo, hi = np.array(lo), np.array(hi)
        e = F.enclose([(lo, hi)], "affine")
        pts = lo[:, None] + (hi - lo)[:, None] * rng.random((lo.size, POINTS))
        pts[:, 0], pts[:, 1] = lo, hi
        v = np.asarray(fmap(pts)).ravel()
        slack = 4 * EPS * np.abs(v) + 1e-300
        bad += int(np.sum((v < e.lower[0][0] - slack) | (v > e.upper[0][0] + slack)))
        finite += int(np.isfinite(e.lower[0][0]) and np.isfinite(e.upper[0][0]))
    return bad, finite


@pytest.mark.parametrize("name", list(OPERATIONS))
def test_every_operation_encloses_its_point_values_in_the_affine_form(name: str) -> None:
    """CasADi's value at 100,000 points of 200 random boxes lies inside the affine form alone, for every
    operation the library's expressions use; the form bounds the value (is finite) on most boxes of each."""
    expr, ra, rb = OPERATIONS[name]
    bad, finite = _affine_violations(expr, ra, rb)
    assert bad == 0 and finite > 0.9 * BOXES


@pytest.mark.parametrize("name", list(CASES))
def test_every_operation_keeps_the_affine_form_sound_across_its_jumps_and_kinks(name: str) -> None:
    """The same across each operation's jumps, kinks, poles and domain edges (the boxes and points of
    tests/test_interval_soundness.py), through the whole enclosure with the affine form intersected in."""
    expr, ra, rb, sa, sb = CASES[name]
    bad, n = _violations_across(expr, ra, rb, sa, sb, seed=2, form="affine")
    assert n > 0.5 * BOXES * POINTS and bad == 0


def test_the_check_objects_to_an_affine_sine_without_its_remainder(monkeypatch) -> None:
    """A sine's Taylor rule with its second-derivative remainder dropped (f'' taken as 0) is caught by the same
    check, and so is a product that forgets the cross terms of its noise symbols."""
    monkeypatch.setitem(affine.SMOOTH, ca.OP_SIN, (lambda x: x.sin(), lambda x: x.cos(), lambda x: 0 * x))
    bad, _ = _affine_violations(ca.sin(a), (-3, 3), None)
    assert bad > 1000
    monkeypatch.undo()
    real_mul = affine._mul

    def forgetful(x, y):  # type: ignore[no-untyped-def]
        c, coeffs, e, A = real_mul(x, y)
        return (c, coeffs, x[2] + y[2], A)

    monkeypatch.setattr(affine, "_mul", forgetful)
    bad, _ = _affine_violations(a * b, (-3, 3), (-3, 3))
    assert bad > 1000


def test_the_affine_form_overestimates_at_second_order() -> None:
    """C(phi, dphi)[0, 0] of eq. (18) over cubes of half-width h around one state (as the natural and centred
    forms' test): the affine form's width minus the range at the cube's 3^6 grid quarters with h (ratio within
    3.5-4.5 from h = 5e-3 to 2.5e-3)."""
    f = _paper_coriolis()
    F = IntervalFunction(f)
    c = np.array([0.3, 0.8, -0.4, 0.5, -0.3, 0.7])
    fmap = f.map(3**6)

    def excess(h: float) -> float:
        g = np.linspace(-h, h, 3)
        pts = np.array(list(itertools.product(*[g + ci for ci in c]))).T
        v = np.asarray(fmap(pts))[0]
        return float(F.enclose([(c - h, c + h)], "affine").width()[0] - (v.max() - v.min()))

    assert 3.5 < excess(5e-3) / excess(2.5e-3) < 4.5


@pytest.fixture(scope="module")
def ur5():  # type: ignore[no-untyped-def]
    from assc_verify.plugins import resolve_with_task

    return resolve_with_task("ur5")


def test_on_a_six_joint_arm_the_affine_form_narrows_the_enclosure_and_never_widens_it(ur5) -> None:
    """The UR5's M (36 entries) and ||G||^2 (the recursive Newton-Euler one) over 12 random boxes of 0.1 rad:
    every sampled value (2,000 points a box) inside the enclosure with the affine form intersected in; that
    enclosure never wider than the natural form's or the natural-and-centred one's; and narrower than the latter
    by a third or more on average (measured: M's entries 1.81 -> 1.33 times their sampled range, ||G||^2's
    7.7 -> 1.7)."""
    n = ur5.n
    q = ca.SX.sym("q", n)
    M, _, G, _ = ur5.dynamics.casadi_terms(q, ca.SX.zeros(n), ca.DM(ur5.dynamics.nominal))
    f_M = ca.Function("M", [q], [ca.vec(M)])
    rng = np.random.default_rng(3)
    for f in (f_M, ca.Function("G2", [q], [ca.sumsqr(G)])):
        F, A = IntervalFunction(f), IntervalFunction(f, affine=True)
        fmap = f.map(2000)
        ratios = []
        for _ in range(12):
            c = rng.uniform(-np.pi, np.pi, n)
            lo, hi = c - 0.05, c + 0.05
            v = np.asarray(fmap(lo[:, None] + (hi - lo)[:, None] * rng.random((n, 2000))))
            e, e_both, e_nat = A.enclose([(lo, hi)]), F.enclose([(lo, hi)]), F.enclose([(lo, hi)], "natural")
            assert np.all(v >= e.lower[0][:, None] - 1e-9) and np.all(v <= e.upper[0][:, None] + 1e-9)
            assert np.all(e.width() <= e_both.width()) and np.all(e.width() <= e_nat.width())
            keep = e_both.width() > 1e-9
            ratios.append(np.mean(e.width()[keep] / e_both.width()[keep]))
        assert np.mean(ratios) < 0.8


def test_the_enclosure_terms_are_the_recursive_newton_euler_terms_and_pinocchios(ur5) -> None:
    """M, C and G two ways on the UR5 at 200 random angles and rates: the recursive Newton-Euler pass (the model's
    casadi_terms) and the terms written for enclosures (the composite-rigid-body algorithm in the double angle,
    its Christoffel symbols, the potential energy's gradient), equal to 1e-10 relative; and the latter's M equal
    to Pinocchio's crba at 20 of them."""
    import pinocchio as pin

    n = ur5.n
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    theta = ca.DM(ur5.dynamics.nominal)
    a, b = ur5.dynamics.casadi_terms(q, v, theta), ur5.dynamics.casadi_enclosure_terms(q, v, theta)
    f = ca.Function("both", [q, v], [a.M, a.C, a.G, b.M, b.C, b.G]).map(200)
    rng = np.random.default_rng(4)
    Q, V = rng.uniform(-np.pi, np.pi, (n, 200)), rng.standard_normal((n, 200))
    out = [np.asarray(x) for x in f(Q, V)]
    for k in range(3):
        assert np.max(np.abs(out[k] - out[k + 3])) <= 1e-10 * np.max(np.abs(out[k]))
    model = ur5.pinocchio_model
    data = model.createData()
    M_enc = ca.Function("M", [q], [b.M])
    for k in range(20):
        M_pin = pin.crba(model, data, Q[:, k])
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        assert np.allclose(np.asarray(M_enc(Q[:, k])), M_pin, rtol=0, atol=1e-10)


def test_the_double_angle_congruence_is_the_rotations_product() -> None:
    """R X R^T two ways at 100 random axes, angles and symmetric X: the product of Rodrigues' matrices and the
    double-angle form of :func:`~assc_verify.dynamics.rigid_body._congruence`, equal to 1e-13."""
    from assc_verify.dynamics.rigid_body import _congruence, _rotation

    rng = np.random.default_rng(6)
    for _ in range(100):
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        X = rng.standard_normal((3, 3))
        X = X + X.T
        t = float(rng.uniform(-7, 7))
        R = np.asarray(_rotation(axis, ca.DM(t)))
        assert np.allclose(np.asarray(_congruence(axis, ca.DM(t), ca.DM(X))), R @ X @ R.T, rtol=0, atol=1e-13)


def test_the_enclosure_terms_enclose_m_narrower_over_wide_boxes(ur5) -> None:
    """The UR5's M over 8 random boxes of 1 rad a joint, enclosed from both expressions (natural and mean-value
    forms intersected): every sampled value inside each, and the enclosure terms' widest entry narrower than the
    recursive Newton-Euler M's on average by a third or more (measured: 15 against 30 kg m^2 at this width)."""
    n = ur5.n
    q = ca.SX.sym("q", n)
    theta = ca.DM(ur5.dynamics.nominal)
    fs = [
        ca.Function("M", [q], [ca.vec(t(q, ca.SX.zeros(n), theta).M)])
        for t in (ur5.dynamics.casadi_terms, ur5.dynamics.casadi_enclosure_terms)
    ]
    rng = np.random.default_rng(7)
    widths = np.zeros((2, 8))
    for k in range(8):
        c = rng.uniform(-np.pi, np.pi, n)
        lo, hi = c - 0.5, c + 0.5
        pts = lo[:, None] + (hi - lo)[:, None] * rng.random((n, 2000))
        for j, f in enumerate(fs):
            e = IntervalFunction(f).enclose([(lo, hi)])
            v = np.asarray(f.map(2000)(pts))
            assert np.all(v >= e.lower[0][:, None] - 1e-9) and np.all(v <= e.upper[0][:, None] + 1e-9)
            widths[j, k] = np.max(e.width())
    assert np.mean(widths[1] / widths[0]) < 0.67


def test_property1_of_a_six_joint_arm_is_certified_through_the_enclosure_terms_and_holds(ur5) -> None:
    """The UR5's Property 1 over its joint box (one turn a joint) through the enclosure terms: b_G certified to
    0.2 % (it was 79 % open after 6,000 boxes of the recursive Newton-Euler G); ||G|| and the extreme eigenvalues
    of M at 20,000 random angles inside the brackets."""
    from assc_verify.certify.property1 import certify_property1

    lo, hi = np.maximum(ur5.lower, -np.pi), np.minimum(ur5.upper, np.pi)
    cert = certify_property1(ur5, lo, hi, rtol=0.002, max_boxes=700, coriolis_boxes=0)
    assert cert.terms.startswith("M by the composite-rigid-body algorithm")
    assert cert.b_G.converged and cert.b_G.gap <= 0.002
    pts = lo + (hi - lo) * np.random.default_rng(5).random((20_000, ur5.n))
    terms = ur5.dynamics.batch_terms(pts, np.zeros_like(pts))
    eig = np.linalg.eigvalsh(terms.M)
    assert np.max(np.linalg.norm(terms.G, axis=1)) <= cert.b_G.bound
    assert cert.m_min.bound <= eig[:, 0].min() and eig[:, -1].max() <= cert.m_max.bound
    assert cert.to_dict()["terms"] == cert.terms
    from assc_verify.certify.property1 import certify_gravity

    alone = certify_gravity(ur5, lo, hi, rtol=0.002, max_boxes=700)  # b_G alone: the same search, the same bracket
    assert (alone.found, alone.bound, alone.boxes) == (cert.b_G.found, cert.b_G.bound, cert.b_G.boxes)


def test_enclosure_terms_that_disagree_with_the_model_are_not_used(ur5, monkeypatch) -> None:
    """Enclosure terms whose M is 1 % off are caught by the check at 64 points of the box: the search then
    encloses the model's own terms, and the certificate says so."""
    from assc_verify.certify.property1 import certify_property1
    from assc_verify.dynamics import Terms
    from assc_verify.dynamics.urdf import UrdfDynamics

    real = UrdfDynamics.casadi_enclosure_terms

    def off(self, x, dx, theta):  # type: ignore[no-untyped-def]
        t = real(self, x, dx, theta)
        return Terms(1.01 * t.M, t.C, t.G, t.F)

    monkeypatch.setattr(UrdfDynamics, "casadi_enclosure_terms", off)
    lo, hi = np.maximum(ur5.lower, -np.pi), np.minimum(ur5.upper, np.pi)
    cert = certify_property1(ur5, lo, hi, rtol=0.01, max_boxes=50, coriolis_boxes=0)
    assert cert.terms.startswith("the model's own M, C and G (its enclosure terms are")
