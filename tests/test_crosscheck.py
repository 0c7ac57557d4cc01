"""The cross-check of eq. (18) against Pinocchio, and each of its checkers fed something wrong."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given

from assc_verify.errors import OptionError
from assc_verify.model.checkers import (
    Tolerance,
    christoffel_check,
    compare_term,
    gravity_check,
    inertia_properties,
    line_integrals,
    skew_check,
)
from assc_verify.model.crosscheck import crosscheck
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP as AMAP
from assc_verify.robots.scorbot.closed_form import SymbolicPaperModel, coriolis_matrix, gravity, mass_matrix
from assc_verify.robots.scorbot.eq18_check import Eq18Model
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.urdf import load_scorbot
from assc_verify.testing import joint_states

_MODEL = load_scorbot()
_PARAMS = PaperParameters()
_SYM = SymbolicPaperModel()
_STATES = joint_states(_MODEL, rate=2.0)  # the pytest plugin's strategy: q inside the joint limits, |dq_i| <= 2
q_st = _STATES.map(lambda s: s[0])
v_st = _STATES.map(lambda s: s[1])


@pytest.fixture(scope="module")
def result():
    return crosscheck(_MODEL, Eq18Model(_PARAMS), samples=400, seed=3)


def test_paper_and_urdf_agree(result) -> None:
    assert result.agree, result.disagreeing
    assert set(result.terms) == {"M", "C", "Cv", "G", "F", "dMdt", "tau"}
    for t in result.terms.values():
        assert t.scale > 0
        assert t.max_rel_err < 1e-12  # far below the 1e-9 tolerance
    assert result.skew_paper.holds and result.skew_urdf.holds
    assert result.skew_paper.fd_agrees and result.skew_urdf.fd_agrees
    assert result.christoffel_paper.holds and result.christoffel_urdf.holds
    assert result.gravity.is_gradient and result.gravity.matches_urdf_potential
    assert all(result.symmetric.values()) and all(result.positive_definite.values())


def test_json_has_the_documented_keys(result) -> None:
    d = result.to_dict()
    for key in (
        "agree",
        "tolerance",
        "terms",
        "skew_paper",
        "skew_urdf",
        "christoffel",
        "gravity_is_gradient",
        "property1",
    ):
        assert key in d
    for term in ("M", "C", "Cv", "G"):
        assert {"max_abs_err", "max_rel_err", "worst_phi"} <= set(d["terms"][term])
    assert {"m_min", "m_max", "b_C", "b_G"} <= set(d["property1"])
    assert "max_abs" in d["skew_paper"] and "max_abs" in d["skew_urdf"]


def test_seed_reproduces_and_changes(result) -> None:
    again = crosscheck(_MODEL, Eq18Model(_PARAMS), samples=400, seed=3)
    other = crosscheck(_MODEL, Eq18Model(_PARAMS), samples=400, seed=4)
    assert again.terms["M"].worst_phi == result.terms["M"].worst_phi
    assert other.terms["C"].worst_phi != result.terms["C"].worst_phi


@given(q_st, v_st)
def test_property_paper_equals_pinocchio(q: np.ndarray, dq: np.ndarray) -> None:
    """Paper (mapped) vs Pinocchio at any state of the box: M, C, G within 1e-15 abs (entries ~1e-2)."""
    phi, dphi = AMAP.phi_from_q(q), AMAP.phi_from_q(dq)
    assert np.abs(AMAP.matrix_q_from_phi(mass_matrix(phi)) - _MODEL.mass_matrix(q)).max() < 1e-15
    assert np.abs(AMAP.matrix_q_from_phi(coriolis_matrix(phi, dphi)) - _MODEL.coriolis_matrix(q, dq)).max() < 1e-15
    assert np.abs(AMAP.tau_q_from_phi(gravity(phi)) - _MODEL.gravity(q)).max() < 1e-15


@given(q_st, v_st)
def test_property_skew_symmetry_both_models(q: np.ndarray, dq: np.ndarray) -> None:
    """x^T (dM/dt - 2C) x = 0 for both models (dM/dt exact), tolerance 1e-15 abs (|dM/dt| < 0.05)."""
    phi, dphi = AMAP.phi_from_q(q), AMAP.phi_from_q(dq)
    N_p = _SYM.batch("dMdt", phi[None], dphi[None], _PARAMS)[0] - 2 * coriolis_matrix(phi, dphi)
    N_u = _MODEL.mass_matrix_dot(q, dq) - 2 * _MODEL.coriolis_matrix(q, dq)
    for N in (N_p, N_u):
        assert np.abs(N + N.T).max() < 1e-15


# ---------------------------------------------------------------- mutations of the URDF
def _mutate(text: str, old: str, new: str) -> str:
    assert text.count(old) >= 1, old
    return text.replace(old, new, 1)


FOREARM_MASS = '<mass value="0.018018018018018018"/>\n      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.005778"'
MUTATIONS = {
    "forearm mass +1%": (FOREARM_MASS, FOREARM_MASS.replace("0.018018018018018018", repr(0.018018018018018018 * 1.01))),
    "forearm iyy +1%": ('iyy="0.005778"', f'iyy="{0.005778 * 1.01!r}"'),
    "upper-arm izz +1%": ('izz="0.009989999999999999"', f'izz="{0.009989999999999999 * 1.01!r}"'),
    "elbow origin +1 mm": (
        '<origin xyz="0.222 0.0 0.0" rpy="0 0 0"/>\n    <axis',
        '<origin xyz="0.223 0.0 0.0" rpy="0 0 0"/>\n    <axis',
    ),
    "shoulder offset ae +1 mm": ('<origin xyz="0.025 0.0 0.35"', '<origin xyz="0.026 0.0 0.35"'),
    "elbow axis flipped": (
        '<axis xyz="0 -1 0"/>\n    <limit lower="-2.26',
        '<axis xyz="0 1 0"/>\n    <limit lower="-2.26',
    ),
    "elbow viscous friction +1%": (
        '<dynamics damping="0.52" friction="0.018"/>\n  </joint>\n  <link name="forearm">',
        '<dynamics damping="0.5252" friction="0.018"/>\n  </joint>\n  <link name="forearm">',
    ),
}
EXPECTED = {
    "forearm mass +1%": {"M", "C", "Cv", "G", "dMdt", "tau"},
    "forearm iyy +1%": {"M", "tau"},
    "upper-arm izz +1%": {"M", "C", "Cv", "dMdt", "tau"},
    "elbow origin +1 mm": {"M", "C", "Cv", "G", "dMdt", "tau"},
    "elbow axis flipped": {"M", "C", "Cv", "G", "dMdt", "tau"},
    "elbow viscous friction +1%": {"F", "tau"},
}


@pytest.mark.parametrize("name", list(MUTATIONS))
def test_each_mutation_is_reported_as_disagreeing(name: str, urdf_text: str, write_urdf) -> None:
    old, new = MUTATIONS[name]
    res = crosscheck(load_scorbot(write_urdf(_mutate(urdf_text, old, new))), Eq18Model(_PARAMS), samples=200, seed=0)
    assert not res.agree
    if name in EXPECTED:
        assert set(res.disagreeing) == EXPECTED[name]
    worst = max(res.terms.values(), key=lambda t: t.max_rel_err)
    assert worst.max_rel_err > 1e-5  # orders of magnitude above the 1e-9 tolerance


@pytest.mark.parametrize(
    ("old", "new"),
    [
        # the base body turns about z only, so its ixx does not enter eq. (18)
        ('ixx="0.0022774774774774777"', 'ixx="0.0023"'),
        # the shoulder height a1 shifts the potential by a constant only
        ('<origin xyz="0.025 0.0 0.35"', '<origin xyz="0.025 0.0 0.351"'),
    ],
    ids=["body ixx", "shoulder height a1"],
)
def test_changes_outside_the_dynamics_are_not_flagged(urdf_text: str, write_urdf, old: str, new: str) -> None:
    """Parameters that do not enter eq. (18) must leave the cross-check agreeing (no false alarms)."""
    assert crosscheck(load_scorbot(write_urdf(_mutate(urdf_text, old, new))), Eq18Model(_PARAMS), samples=200).agree


def test_wrong_paper_table_is_reported(scorbot: RigidBodyModel) -> None:
    res = crosscheck(scorbot, Eq18Model(dataclasses.replace(_PARAMS, kappa2=0.00202)), samples=200)
    assert not res.agree and {"M", "G"} <= set(res.disagreeing)
    assert res.gravity.is_gradient and not res.gravity.matches_urdf_potential


@pytest.mark.parametrize(("samples", "seed"), [(0, 0), (-5, 0), (10, -1), (2.5, 0)])
def test_bad_options(scorbot: RigidBodyModel, samples, seed) -> None:
    with pytest.raises(OptionError):
        crosscheck(scorbot, Eq18Model(), samples=samples, seed=seed)


# ---------------------------------------------------------------- each checker objects
def test_compare_term_objects_to_a_small_error() -> None:
    tol = Tolerance()
    ref = np.ones((10, 3, 3)) * 0.01
    bad = ref.copy()
    bad[7, 1, 2] += 1e-9  # 1e-7 relative
    phi = np.zeros((10, 3))
    res = compare_term("M", ref, bad, phi, phi, tol)
    assert not res.agree and res.worst_sample == 7
    assert compare_term("M", ref, ref + 1e-13, phi, phi, tol).agree


def test_skew_check_objects_to_a_non_christoffel_C(rng) -> None:
    phi, dphi = rng.uniform(-2, 2, (50, 3)), rng.uniform(-2, 2, (50, 3))
    Md = _SYM.batch("dMdt", phi, dphi, _PARAMS)
    h = 1e-6
    Md_fd = (mass_matrix(phi + h * dphi) - mass_matrix(phi - h * dphi)) / (2 * h)
    tol = Tolerance()
    good = skew_check(Md, coriolis_matrix(phi, dphi), Md_fd, tol, rng)
    bad = skew_check(Md, _SYM.batch("alternative_C", phi, dphi, _PARAMS), Md_fd, tol, rng)
    assert good.holds and good.fd_agrees
    assert not bad.holds and bad.max_abs > 1e-4
    wrong_dot = skew_check(1.01 * Md, coriolis_matrix(phi, dphi), Md_fd, tol, rng)
    assert not wrong_dot.fd_agrees and not wrong_dot.holds


def test_christoffel_check_objects(rng) -> None:
    phi, dphi = rng.uniform(-2, 2, (30, 3)), rng.uniform(-2, 2, (30, 3))
    chr_ = _SYM.batch("christoffel_C", phi, dphi, _PARAMS)
    assert christoffel_check(coriolis_matrix(phi, dphi), chr_, Tolerance()).holds
    assert not christoffel_check(_SYM.batch("alternative_C", phi, dphi, _PARAMS), chr_, Tolerance()).holds


def test_line_integrals_tell_a_gradient_from_a_rotation(rng) -> None:
    """Loop integral of a gradient field is 0; of the rotation (-x2, x1, 0) it is twice the enclosed area."""
    a, b, c = (rng.uniform(-1, 1, (20, 3)) for _ in range(3))

    def grad(x):  # gradient of sin(x1) x2 + x3^2
        return np.column_stack([np.cos(x[:, 0]) * x[:, 1], np.sin(x[:, 0]), 2 * x[:, 2]])

    def rot(x):
        return np.column_stack([-x[:, 1], x[:, 0], np.zeros(len(x))])

    loop = lambda f: line_integrals(f, a, b) + line_integrals(f, b, c) + line_integrals(f, c, a)  # noqa: E731
    assert np.abs(loop(grad)).max() < 1e-14
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    assert np.allclose(loop(rot), area2, atol=1e-14)


def test_gravity_check_objects_to_a_field_without_potential(scorbot: RigidBodyModel, rng) -> None:
    """Eq. (18)'s G plus a rotational part (-c phi3, 0, c phi1) has no potential: both tests must say so."""
    c = 0.01

    def G_rot(x):
        return gravity(x) + c * np.column_stack([-x[:, 2], np.zeros(len(x)), x[:, 0]])

    def J_rot(x):
        J = _SYM.batch("dGdphi", x, None, _PARAMS)
        J[:, 0, 2] -= c
        J[:, 2, 0] += c
        return J

    lo, hi = scorbot.lower, scorbot.upper
    args = (scorbot, AMAP, lo, hi, rng, Tolerance())
    eq18 = Eq18Model(_PARAMS)
    assert gravity_check(eq18.gravity, eq18.gravity_jacobian, *args).is_gradient
    bad = gravity_check(G_rot, J_rot, *args)
    assert not bad.is_gradient and bad.curl_max == pytest.approx(2 * c)
    assert bad.loop_integral_max > 1e-4 and not bad.matches_urdf_potential


def test_inertia_properties_object_to_asymmetric_or_indefinite_matrices() -> None:
    good = np.stack([np.diag([1.0, 2.0, 3.0])] * 4)
    assert inertia_properties(good) == (0.0, 1.0)
    asym = good.copy()
    asym[2, 0, 1] = 1e-3
    assert inertia_properties(asym)[0] == pytest.approx(1e-3)
    indefinite = good.copy()
    indefinite[1] = np.diag([1.0, -0.5, 2.0])
    assert inertia_properties(indefinite)[1] == pytest.approx(-0.5)


# A table with every kappa distinct, realised as a rigid body: the paper's own table has
# kappa5 = kappa6, kappa8 = kappa9 = kappa10 and kappa12 = kappa13, so an index error between those
# would pass every test that uses only it.
_FACTORS = (1.02, 1.05, 1.03, 0.97, 1.08, 1.04, 0.99, 1.01, 1.06, 0.95, 1.10, 0.90, 1.15)
_DISTINCT = dataclasses.replace(
    _PARAMS, **{f"kappa{i + 1}": float(_PARAMS.kappa()[i] * f) for i, f in enumerate(_FACTORS)}
)


@pytest.fixture(scope="module")
def distinct_urdf(tmp_path_factory) -> RigidBodyModel:
    from assc_verify.robots.scorbot.urdf import scorbot_urdf_xml

    path = tmp_path_factory.mktemp("distinct") / "distinct.urdf"
    path.write_text(scorbot_urdf_xml(_DISTINCT), encoding="utf-8")
    return load_scorbot(path)


def test_a_table_with_distinct_kappas_agrees_with_its_rigid_body(distinct_urdf) -> None:
    """Eq. (18) with the distinct table against Pinocchio on the URDF realised from it: every term to
    1e-12 relative (rounding is 1e-16), friction included (the URDF's <dynamics> tags)."""
    assert len(set(_DISTINCT.kappa().tolist())) == 13
    res = crosscheck(distinct_urdf, Eq18Model(_DISTINCT), samples=200, seed=5)
    assert res.agree, res.disagreeing
    assert max(t.max_rel_err for t in res.terms.values()) < 1e-12


@pytest.mark.parametrize(
    ("a", "b", "terms"),
    [(5, 6, {"M"}), (3, 6, {"M"}), (4, 7, {"M"}), (1, 2, {"G"}), (8, 9, {"F"}), (9, 10, {"F"}), (12, 13, {"F"})],
    ids=lambda x: str(x),
)
def test_swapping_two_kappas_is_caught(distinct_urdf, a: int, b: int, terms: set) -> None:
    """The same URDF against eq. (18) with kappa_a and kappa_b exchanged: the named terms disagree."""
    swapped = dataclasses.replace(
        _DISTINCT, **{f"kappa{a}": getattr(_DISTINCT, f"kappa{b}"), f"kappa{b}": getattr(_DISTINCT, f"kappa{a}")}
    )
    res = crosscheck(distinct_urdf, Eq18Model(swapped), samples=100, seed=5)
    assert not res.agree
    assert terms <= set(res.disagreeing)


@pytest.mark.parametrize("fn", ["mass_matrix", "coriolis_matrix", "gravity", "friction"])
def test_each_term_uses_the_parameters_it_is_given(fn: str) -> None:
    """Each closed-form term with the distinct table differs from the same term with the paper's."""
    from assc_verify.robots.scorbot import closed_form

    phi, dphi = np.array([0.3, 0.7, -0.4]), np.array([0.5, -1.1, 0.8])
    f = getattr(closed_form, fn)
    args = (dphi,) if fn == "friction" else (phi, dphi) if fn == "coriolis_matrix" else (phi,)
    assert np.abs(f(*args, _DISTINCT) - f(*args, _PARAMS)).max() > 1e-6


def _rot_field(c: float):
    def G_rot(x):
        return gravity(x) + c * np.column_stack([-x[:, 2], np.zeros(len(x)), x[:, 0]])

    return G_rot


def test_gravity_loop_integrals_catch_a_lying_jacobian(scorbot: RigidBodyModel, rng) -> None:
    """The two routes are independent: a field without potential passed with eq. (18)'s own
    (symmetric) Jacobian passes the curl test, and the loop integrals still object."""
    args = (scorbot, AMAP, scorbot.lower, scorbot.upper, rng, Tolerance())
    lying = gravity_check(_rot_field(0.01), Eq18Model(_PARAMS).gravity_jacobian, *args)  # eq. (18)'s, curl-free
    assert lying.curl_max < 1e-12
    assert not lying.is_gradient and lying.loop_integral_max > 1e-4


@pytest.mark.parametrize("size", [1e-3, 1.0, 1e3])
def test_gravity_check_tolerance_scales_with_the_field(scorbot: RigidBodyModel, size: float) -> None:
    """The verdict does not depend on units: eq. (18)'s G times `size` is a gradient, and the same
    field plus a non-gradient part of 1e-6 of its size is not, whatever `size` is."""
    Gmax = float(np.abs(gravity(AMAP.phi_from_q(np.zeros((1, 3))))).max())
    args = (scorbot, AMAP, scorbot.lower, scorbot.upper, np.random.default_rng(2), Tolerance())

    def J(x):
        return size * _SYM.batch("dGdphi", x, None, _PARAMS)

    assert gravity_check(lambda x: size * gravity(x), J, *args).is_gradient
    bent = _rot_field(1e-6 * Gmax)
    res = gravity_check(lambda x: size * bent(x), J, *args)
    assert not res.is_gradient


def test_skew_along_the_path(scorbot: RigidBodyModel) -> None:
    """Property 2 along the sweep: the paper's and Pinocchio's C at rounding, the alternative C far off."""
    from assc_verify.robots.scorbot.eq18_check import skew_along_path

    sp = skew_along_path(scorbot, duration=5.0, points=101)
    assert sp.t.shape == (101,) and sp.q.shape == (101, 3) and sp.t[-1] == 5.0
    assert sp.paper.max() < 1e-15 and sp.urdf.max() < 1e-15 and sp.quadratic_paper.max() < 1e-15
    assert sp.alternative.max() > 1e-4
    lo, hi = scorbot.lower, scorbot.upper
    assert np.all(sp.q >= lo + 0.09 * (hi - lo)) and np.all(sp.q <= hi - 0.09 * (hi - lo))  # 80 % of each range


@pytest.mark.parametrize(("kw", "name"), [({"duration": 0.0}, "duration"), ({"duration": np.inf}, "duration"),
                                          ({"points": 1}, "points")])  # fmt: skip
def test_skew_along_path_refuses_bad_options(scorbot: RigidBodyModel, kw: dict, name: str) -> None:
    from assc_verify.robots.scorbot.eq18_check import skew_along_path

    with pytest.raises(OptionError) as err:
        skew_along_path(scorbot, **kw)
    assert err.value.option == name
