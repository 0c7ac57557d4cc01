"""Controller parts: RBF basis, fuzzy gain, and each law evaluated by two backends."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from assc_verify.control import BUILT_IN, FuzzyGain, make_controller, rbf
from assc_verify.control.laws import CENTRES
from assc_verify.control.ops import CASADI, NUMPY
from assc_verify.errors import OptionError, ParameterError
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters

_FUZZY = FuzzyGain()
x15 = st.lists(st.floats(-50, 50), min_size=15, max_size=15).map(np.array)


@given(x15)
def test_rbf_basis_in_zero_one(x: np.ndarray) -> None:
    h = rbf(NUMPY, x, CENTRES, 10.0)
    assert h.shape == (7,) and np.all(h > 0) and np.all(h <= 1.0)
    direct = np.exp(-np.array([np.sum((x - c) ** 2) for c in CENTRES]) / 100.0)  # eq. (6) written out
    assert np.allclose(h, direct, rtol=1e-10, atol=1e-300)


def test_the_centres_are_the_papers() -> None:
    assert CENTRES == (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)  # Sec. 3.1: c_j = -1.5 ... 1.5, seven nodes


def test_rbf_peaks_at_its_centre() -> None:
    h = rbf(NUMPY, np.full(15, 0.5), CENTRES, 10.0)
    assert h[4] == 1.0 and np.argmax(h) == 4


@given(st.floats(0, 5), st.floats(0, 5))
def test_fuzzy_gain_monotone_and_bounded(a: float, b: float) -> None:
    lo, hi = sorted((a, b))
    bmin, bmax = _FUZZY.beta_range(0.5)
    assert bmin <= _FUZZY.beta(lo) <= _FUZZY.beta(hi) + 1e-12 <= bmax + 1e-12


def test_fuzzy_gain_values_at_rule_peaks() -> None:
    """At a rule's peak only that rule fires; the output is that triangle's centroid on [0, 1]."""
    assert _FUZZY.centroid(3 / 6) == pytest.approx(0.5, abs=1e-9)
    # AO is the half triangle on [0, 1/6] with its peak at 0: centroid 1/18; the output grid's spacing
    # (1/1000) puts the discrete centroid within 5e-4 of it
    assert _FUZZY.centroid(0.0) == pytest.approx(1 / 18, abs=5e-4)
    assert _FUZZY.beta(10.0, K1=1.0, K2=0.5) == pytest.approx(0.5 * (1 - 1 / 18), abs=3e-4)


def test_fuzzy_table_matches_exact_mamdani() -> None:
    """The lookup table both engines use against the exact Mamdani evaluation: 1e-4 absolute."""
    u = np.random.default_rng(0).uniform(0, 1, 500)
    tab = _FUZZY.casadi_table()
    assert np.abs(np.asarray(tab(u.reshape(1, -1))).ravel() - _FUZZY.centroid(u)).max() < 1e-4


def test_fuzzy_table_finds_its_interval_by_arithmetic() -> None:
    """The CasADi table (the knot's index from u (n - 1), no search) against the same interpolant with a
    binary search: equal to the last bit at 2,000 random points and at the ends, and to 1e-15 within a
    few rounding errors of every knot, where the two may pick neighbouring pieces; and against np.interp
    (the NumPy engine's table, another formula for the same line) to 1e-15 everywhere."""
    tab = _FUZZY.casadi_table()
    u, c = _FUZZY.numpy_table()
    search = ca.interpolant("search", "linear", [u], c, {"lookup_mode": ["binary"]})
    x = np.concatenate([np.random.default_rng(3).uniform(0, 1, 2000), [0.0, 1.0]])
    near = np.concatenate([u + d * np.spacing(u) for d in (-2, -1, 0, 1, 2)]).clip(0.0, 1.0)

    def ev(f: ca.Function, v: np.ndarray) -> np.ndarray:
        return np.asarray(f(v.reshape(1, -1))).ravel()

    np.testing.assert_array_equal(ev(tab, x), ev(search, x))
    np.testing.assert_allclose(ev(tab, near), ev(search, near), rtol=0, atol=1e-15)
    both = np.concatenate([x, near])
    np.testing.assert_allclose(ev(tab, both), np.interp(both, u, c), rtol=0, atol=1e-15)


def test_fuzzy_rejects_bad_shapes() -> None:
    with pytest.raises(ParameterError):
        FuzzyGain(input_peaks=(0.0, 0.5, 1.0))
    with pytest.raises(ParameterError):
        FuzzyGain(output_half_widths=(0.1,) * 6 + (-0.1,))


@pytest.mark.parametrize("name", BUILT_IN)
def test_numpy_and_casadi_laws_agree(name: str) -> None:
    """The same law through both backends at random states: tau and dW to 1e-12 relative."""
    c = make_controller(name)
    p = PaperParameters()
    rng = np.random.default_rng(1)
    nw = c.weight_count(3)
    n = 15 + nw
    xs = ca.SX.sym("x", n)
    gs = ca.SX.sym("g", len(c.gain_vector()))
    ps = ca.SX.sym("p", 18)
    tau_s, dW_s, _ = c.law(
        CASADI.with_model(PaperDynamics()),
        c.gain_values(gs),
        xs[0:3],
        xs[3:6],
        (xs[6:9], xs[9:12], xs[12:15]),
        xs[15:],
        ps,
    )
    f = ca.Function("f", [xs, gs, ps], [tau_s, dW_s])
    for _ in range(10):
        x = np.concatenate([rng.normal(size=15), 0.1 * rng.normal(size=nw)])
        ref = (x[6:9], x[9:12], x[12:15])
        tau, dW, _ = c.law(
            NUMPY.with_model(PaperDynamics()),
            c.gain_values(c.gain_vector()),
            x[0:3],
            x[3:6],
            ref,
            x[15:],
            p.as_vector(),
        )
        tv, dv = f(x, c.gain_vector(), p.as_vector())
        assert np.allclose(np.asarray(tv).ravel(), tau, rtol=1e-12, atol=1e-12)
        if c.adaptive:
            assert np.allclose(np.asarray(dv).ravel(), dW, rtol=1e-12, atol=1e-12)


def test_assc_law_by_hand() -> None:
    """Eqs. (2), (3), (7), (9), (11) evaluated by hand at one state against the library's law."""
    c = make_controller("assc")
    g = c.gains
    rng = np.random.default_rng(3)
    phi, dphi, phid, dphid, ddphid = (rng.normal(size=3) for _ in range(5))
    W = 0.05 * rng.normal(size=(7, 3))
    e, de = phid - phi, dphid - dphi
    ebar = np.array([e[0] - e[1], e[1] - e[2], e[2] - e[0]])
    debar = np.array([de[0] - de[1], de[1] - de[2], de[2] - de[0]])
    z, dz = e + g.L1 * ebar, de + g.L1 * debar
    s = de + g.L2 * z
    x = np.concatenate([z, dz, phid, dphid, ddphid])
    paper_centres = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)  # Sec. 3.1
    h = np.exp(-np.array([np.sum((x - cj) ** 2) for cj in paper_centres]) / g.b**2)
    beta = _FUZZY.beta(np.linalg.norm(s), g.K1, g.K2)
    tau = W.T @ h + g.K * s + beta * np.sign(s)
    dW = g.F * np.outer(h, s) - g.k * g.F * np.linalg.norm(s) * W
    tau_l, dW_l, extra = c.law(
        NUMPY,
        c.gain_values(c.gain_vector()),
        phi,
        dphi,
        (phid, dphid, ddphid),
        W.reshape(-1, order="F"),
        PaperParameters(),
    )
    assert np.allclose(tau_l, tau, rtol=0, atol=2e-4 * g.K2)  # table vs exact fuzzy: < 1e-4 on beta
    assert np.allclose(dW_l.reshape(7, 3, order="F"), dW, rtol=1e-12)
    assert np.allclose(extra["s"], s)


def test_unknown_controller() -> None:
    with pytest.raises(OptionError, match="choose one of"):
        make_controller("pid")
