"""The cross-check's pieces on inputs whose answer is known by hand.

Each checker of `assc_verify.model.crosscheck` is fed a case it must accept and one it must object
to; the sampling box, the samples, the tolerance scales and the path of the skew-symmetry figure are
compared with their documented definitions.  Two computations that must agree, and their tolerance:
the skew path's rates against central differences of its angles (1e-6 of the rates' size), and a
constant gravity field's check scale against max |G| times the box diagonal (to rounding, 1e-15).
"""

from __future__ import annotations

import dataclasses
import time
from types import SimpleNamespace

import numpy as np
import pytest

from assc_verify.errors import OptionError, ResourceError
from assc_verify.model.checkers import (
    Tolerance,
    compare_term,
    gravity_check,
    inertia_properties,
    sample_errors,
    skew_check,
)
from assc_verify.model.crosscheck import CrossCheckResult, crosscheck, draw_samples, sample_box
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.eq18_check import Eq18Model, skew_along_path
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters
from assc_verify.robots.scorbot.urdf import load_scorbot


@pytest.fixture(scope="module")
def urdf():
    return load_scorbot()


@pytest.fixture(scope="module")
def result(urdf) -> CrossCheckResult:
    return crosscheck(urdf=urdf, model=Eq18Model(PaperParameters(), property1_grid=11), samples=50, seed=2)


# ----------------------------------------------------------------------------- the sampling box


def _model(lower, upper, velocity):
    return SimpleNamespace(lower=np.array(lower, float), upper=np.array(upper, float),
                           velocity_limit=np.array(velocity, float))  # fmt: skip


def test_sample_box_keeps_a_urdfs_finite_limits() -> None:
    lo, hi, v = sample_box(_model([-1.0, -0.5, -500.0], [1.0, 0.5, 500.0], [0.5, 3.0, 1.5]))
    assert lo.tolist() == [-1.0, -0.5, -500.0] and hi.tolist() == [1.0, 0.5, 500.0]  # 1000 rad wide: kept
    assert v.tolist() == [0.5, 3.0, 1.5]  # a rate limit below 1 rad/s is a limit too


@pytest.mark.parametrize(
    "joint, lower, upper, why",
    [
        (0, -np.inf, 1.0, "an infinite lower limit"),
        (1, 0.0, np.inf, "an infinite upper limit"),
        (2, 0.3, 0.3, "a range of zero width"),
        (0, 0.4, 0.2, "an inverted range"),
        (1, -500.5, 500.0, "a range wider than 1000 rad (a continuous joint's placeholder)"),
    ],
)
def test_sample_box_replaces_limits_that_cannot_be_sampled(joint, lower, upper, why) -> None:
    lower_ = [-1.0, -1.0, -1.0]
    upper_ = [1.0, 1.0, 1.0]
    lower_[joint], upper_[joint] = lower, upper
    lim = JointLimits()
    lo, hi, _ = sample_box(_model(lower_, upper_, [1.0, 1.0, 1.0]), (lim.lower, lim.upper, lim.velocity))
    assert lo[joint] == lim.lower[joint] and hi[joint] == lim.upper[joint], why
    others = [j for j in range(3) if j != joint]
    assert lo[others].tolist() == [-1.0, -1.0] and hi[others].tolist() == [1.0, 1.0]


@pytest.mark.parametrize("bad", [0.0, -1.0, np.inf, np.nan])
def test_sample_box_replaces_a_rate_limit_that_is_not_positive_and_finite(bad) -> None:
    lim = JointLimits(velocity=2.5)
    _, _, v = sample_box(_model([-1, -1, -1], [1, 1, 1], [bad, 0.25, 4.0]), (lim.lower, lim.upper, lim.velocity))
    assert v.tolist() == [2.5, 0.25, 4.0]


def test_the_samples_fill_their_documented_boxes() -> None:
    lo, hi, v = np.array([-1.0, 0.0, 2.0]), np.array([1.0, 0.5, 3.0]), np.array([0.5, 2.0, 4.0])
    q, dq, ddq = draw_samples(np.random.default_rng(0), lo, hi, v, 20000)
    assert q.shape == dq.shape == ddq.shape == (20000, 3)
    for x, a, b in ((q, lo, hi), (dq, -v, v), (ddq, -10 * v, 10 * v)):
        assert np.all(x >= a) and np.all(x <= b)
        width = b - a
        assert np.all(x.min(axis=0) < a + 0.01 * width) and np.all(x.max(axis=0) > b - 0.01 * width)


# ----------------------------------------------------------------------------- tolerances and terms


@pytest.mark.parametrize("field", ["rtol", "atol", "fd_rtol", "fd_step"])
@pytest.mark.parametrize("bad", [0.0, -0.5, np.nan, np.inf])
def test_a_tolerance_must_be_finite_and_positive(field, bad) -> None:
    with pytest.raises(OptionError, match=field):
        Tolerance(**{field: bad})
    assert getattr(Tolerance(**{field: 0.25}), field) == 0.25


def test_compare_term_measures_the_worst_sample_relative_to_the_papers_scale() -> None:
    phi = np.arange(12.0).reshape(4, 3)
    paper = np.array([[1.0, -4.0], [2.0, 0.0], [0.5, 0.5], [0.0, 1.0]])
    urdf = paper + np.array([[0.0, 0.0], [0.0, 0.25], [0.0, 0.0], [0.1, 0.0]])
    t = compare_term("X", paper, urdf, phi, -phi, Tolerance(rtol=0.1, atol=1e-12))
    assert t.max_abs_err == 0.25 and t.scale == 4.0 and t.max_rel_err == 0.25 / 4.0
    assert t.worst_sample == 1 and t.worst_phi == [3.0, 4.0, 5.0] and t.worst_dphi == [-3.0, -4.0, -5.0]
    assert t.agree  # 0.25 <= 1e-12 + 0.1 * 4
    assert not compare_term("X", paper, urdf, phi, phi, Tolerance(rtol=0.01, atol=1e-12)).agree


def test_a_term_that_is_zero_on_the_paper_side_has_an_infinite_or_zero_relative_error() -> None:
    phi = np.zeros((2, 3))
    zero = np.zeros((2, 3))
    t = compare_term("Z", zero, zero + 1e-3, phi, phi, Tolerance())
    assert t.scale == 0.0 and t.max_rel_err == float("inf") and not t.agree
    same = compare_term("Z", zero, zero, phi, phi, Tolerance())
    assert same.max_rel_err == 0.0 and same.agree


@pytest.mark.parametrize("shapes", [((3, 1), (3, 3)), ((3, 3), (3, 1)), ((1, 3), (3, 3))])
def test_compare_term_refuses_sides_of_different_shapes(shapes) -> None:
    """Shapes that NumPy would broadcast are refused too: a (3, 1) term is not a (3, 3) one."""
    a, b = np.zeros(shapes[0]), np.zeros(shapes[1])
    with pytest.raises(ValueError, match="term S: shapes"):
        compare_term("S", a, b, np.zeros((3, 3)), np.zeros((3, 3)), Tolerance())


def test_sample_errors_is_the_largest_entry_per_sample() -> None:
    a = np.zeros((3, 2, 2))
    b = a.copy()
    b[0, 1, 1], b[1, 0, 1], b[2] = -2.0, 0.5, 0.125
    assert sample_errors(a, b).tolist() == [2.0, 0.5, 0.125]


def test_inertia_properties_are_of_the_symmetric_part() -> None:
    M = np.array([[[2.0, 1.0], [-1.0, 3.0]], [[4.0, 0.0], [0.0, 5.0]]])  # the first is not symmetric
    asym, min_eig = inertia_properties(M)
    assert asym == 2.0
    assert min_eig == pytest.approx(2.0, abs=1e-15)  # eig of diag(2, 3) and diag(4, 5), not of a triangle


# ----------------------------------------------------------------------------- Property 2 and G


def test_skew_check_on_a_skew_and_a_non_skew_matrix() -> None:
    rng = np.random.default_rng(0)
    n = 5
    K = rng.standard_normal((n, 3, 3))
    C = 0.5 * (K + np.swapaxes(K, 1, 2))  # symmetric, so dM/dt - 2C with dM/dt = 2C is 0
    good = skew_check(2 * C, C, 2 * C, Tolerance(), np.random.default_rng(1))
    assert good.holds and good.max_abs == 0.0 and good.fd_agrees
    eye = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    bad = skew_check(eye, np.zeros((n, 3, 3)), eye, Tolerance(), np.random.default_rng(1))
    assert not bad.holds and bad.max_abs == 2.0 and bad.scale == 1.0
    assert bad.max_quadratic == pytest.approx(1.0, abs=1e-14)  # x^T I x for a unit vector x


def test_skew_checks_finite_differences_relative_to_the_scale() -> None:
    n = 2
    Mdot = np.broadcast_to(np.diag([2.0, 1.0, 0.5]), (n, 3, 3)).copy()  # scale 2
    tol = Tolerance(fd_rtol=1e-6)
    near = skew_check(Mdot, 0.5 * Mdot, Mdot + 1.5e-6, tol, np.random.default_rng(0))
    far = skew_check(Mdot, 0.5 * Mdot, Mdot + 3e-6, tol, np.random.default_rng(0))
    assert near.fd_agrees and not far.fd_agrees  # bound 1e-14 + 1e-6 * 2


def test_symmetry_and_definiteness_of_a_result(result) -> None:
    assert result.symmetric == {"paper": True, "urdf": True}
    assert result.positive_definite == {"paper": True, "urdf": True}
    off = dataclasses.replace(result, symmetry={"paper": 1.0, "urdf": 0.0})
    assert off.symmetric == {"paper": False, "urdf": True}
    for eig, expected in ((0.0, False), (-0.5, False), (1e-12, True)):
        assert dataclasses.replace(result, min_eigenvalue={"paper": eig, "urdf": 1.0}).positive_definite == {
            "paper": expected,
            "urdf": True,
        }


BOX_LO, BOX_HI = np.array([-1.0, -0.5, -0.25]), np.array([1.0, 1.5, 0.75])


def _gravity(G, J):
    return gravity_check(G_phi=G, dG_dphi=J, urdf=load_scorbot(), amap=SCORBOT_ANGLE_MAP, q_lo=BOX_LO,
                         q_hi=BOX_HI, rng=np.random.default_rng(0), tol=Tolerance(), n_paths=16)  # fmt: skip


def test_a_constant_field_is_a_gradient_with_the_documented_scale() -> None:
    c = np.array([0.3, -1.2, 0.4])
    g = _gravity(lambda x: np.broadcast_to(c, x.shape).copy(), lambda x: np.zeros((x.shape[0], 3, 3)))
    assert g.is_gradient and g.curl_max == 0.0
    diag = np.linalg.norm(BOX_HI - BOX_LO)
    assert g.scale == pytest.approx(1.2 * diag, rel=1e-15)
    assert not g.matches_urdf_potential  # a constant field is not the URDF's gravity


def test_a_field_with_curl_is_not_a_gradient() -> None:
    def G(x):  # G = (-phi2, phi1, 0): curl 2 about phi3
        return np.stack([-x[:, 1], x[:, 0], np.zeros(len(x))], axis=1)

    def J(x):
        out = np.zeros((x.shape[0], 3, 3))
        out[:, 0, 1], out[:, 1, 0] = -1.0, 1.0
        return out

    g = _gravity(G, J)
    assert not g.is_gradient and g.curl_max == 2.0 and g.loop_integral_max > 1e-3


def test_a_jacobian_that_contradicts_a_gradient_field_is_caught() -> None:
    """The loop integrals of a gradient vanish, but a Jacobian that is not symmetric means the
    derivative given for G is not the derivative of a potential: the curl test alone objects."""
    c = np.array([0.3, -1.2, 0.4])

    def J(x):
        out = np.zeros((x.shape[0], 3, 3))
        out[:, 0, 2] = 1.0
        return out

    g = _gravity(lambda x: np.broadcast_to(c, x.shape).copy(), J)
    assert g.loop_integral_max < 1e-12 and g.curl_max == 1.0 and not g.is_gradient


# ----------------------------------------------------------------------------- the skew path


def test_the_skew_paths_rates_are_the_derivative_of_its_angles(urdf) -> None:
    sp = skew_along_path(urdf=urdf, params=PaperParameters(), duration=6.0, points=6001)
    dt = sp.t[1] - sp.t[0]
    fd = (sp.q[2:] - sp.q[:-2]) / (2 * dt)
    assert np.abs(fd - sp.dq[1:-1]).max() < 1e-6 * np.abs(sp.dq).max()
    assert sp.t[0] == 0.0 and sp.t[-1] == 6.0 and sp.paper.shape == sp.urdf.shape == (6001,)


def test_the_skew_path_sweeps_80_percent_of_each_range(urdf) -> None:
    sp = skew_along_path(urdf, duration=40.0, points=4001)
    lo, hi, _ = sample_box(urdf, Eq18Model().limits)
    span = sp.q.max(axis=0) - sp.q.min(axis=0)
    assert np.all(span <= 0.8 * (hi - lo) + 1e-12) and np.all(span > 0.79 * (hi - lo))
    assert np.allclose(0.5 * (sp.q.max(axis=0) + sp.q.min(axis=0)), 0.5 * (lo + hi), atol=0.01 * (hi - lo).max())


def test_the_skew_path_defaults_and_bad_options(urdf) -> None:
    sp = skew_along_path(urdf)
    assert sp.t[-1] == 10.0 and sp.t.size == 501  # the documented defaults
    assert skew_along_path(urdf, duration=0.5, points=2).paper.shape == (2,)
    for kw, name in (({"duration": -1.0}, "duration"), ({"duration": 0.0}, "duration"),
                     ({"duration": float("nan")}, "duration"), ({"points": 1}, "points")):  # fmt: skip
        with pytest.raises(OptionError, match=name):
            skew_along_path(urdf, **kw)


# ----------------------------------------------------------------------------- the result


def test_results_are_immutable_values(result) -> None:
    path = skew_along_path(load_scorbot(), points=2)
    for obj in (result, result.tolerance, result.terms["M"], result.skew_paper, result.christoffel_paper,
                result.gravity, path):  # fmt: skip
        name = dataclasses.fields(obj)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, getattr(obj, name))


def test_the_same_inputs_give_an_equal_result_and_a_short_repr(urdf, result) -> None:
    again = crosscheck(urdf, Eq18Model(PaperParameters(), property1_grid=11), samples=50, seed=2)
    assert dataclasses.replace(again, wall_time_s=0.0) == dataclasses.replace(result, wall_time_s=0.0)
    assert "sample_errors" not in repr(result)
    assert set(result.sample_errors) == set(result.terms) and result.sample_errors["M"].shape == (50,)


def test_the_documented_defaults_and_the_smallest_run(urdf) -> None:
    t0 = time.perf_counter()
    one = crosscheck(urdf, Eq18Model(), samples=1)
    elapsed = time.perf_counter() - t0
    assert one.samples == 1 and one.seed == 0 and one.property1.grid == 121 and one.agree
    assert 0.0 < one.wall_time_s <= elapsed
    with pytest.raises(ResourceError, match="samples"):  # the README's limit of 1,000,000 samples
        crosscheck(urdf, Eq18Model(), samples=1_000_001)
    default = crosscheck(urdf, Eq18Model(property1_grid=11))
    assert default.samples == 1000 and default.seed == 0
