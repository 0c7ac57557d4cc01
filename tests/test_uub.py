"""The UUB constants recomputed from their definitions, and the fuzzy gain's exact range and edges.

uub_constants() fits the ideal weights W, takes the worst residual eps_m, and derives eta1, eta2
and the proof's beta. Each is checked here against a second computation from its definition: the
closed loop's own approximation error evaluated at the returned W (two routes to psi - h^T W),
the formulas of eqs. (16)-(17), and the fuzzy system's output scanned on a grid.
"""

from __future__ import annotations

import numpy as np
import pytest

from assc_verify.control import FuzzyGain
from assc_verify.errors import ArgumentTypeError, OptionError, ParameterError
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario
from assc_verify.stability import Domain
from assc_verify.stability.constants import disturbance_bound, uub_constants
from assc_verify.stability.lyapunov import ClosedLoop

DOM = Domain(samples=3000)


@pytest.fixture(scope="module")
def loop() -> ClosedLoop:
    return ClosedLoop(robot=scorbot())


@pytest.fixture(scope="module")
def consts(loop: ClosedLoop):
    return uub_constants(loop, DOM, seed=4)


def test_the_ideal_weights_reproduce_their_own_residuals(loop: ClosedLoop, consts) -> None:
    """Route 1: the fit's RMS residual as uub_constants reports it. Route 2: the closed loop's
    eps = psi - h^T W at the same seeded samples, with W passed as the loop reads it (column-major
    7 x 3). They must agree to rounding (1e-10 relative)."""
    t, e, de = DOM.sample(int(DOM.samples), np.random.default_rng(4))
    out = loop.evaluate(t, e, de, np.zeros(21), np.zeros((t.size, 3)), np.array(consts.W), beta=0.0)
    eps = np.linalg.norm(out["eps"], axis=1)
    assert np.sqrt(np.mean(eps**2)) == pytest.approx(consts.fit_rms, rel=1e-10)
    assert eps.max() == pytest.approx(consts.eps_m_sample, rel=1e-10)
    # the fit does better than no network (W = 0 leaves psi itself); measured 0.096 against 0.123 N m,
    # since seven nearly collinear activations carry only part of psi
    assert consts.fit_rms < 0.9 * consts.psi_rms


def test_the_reported_worst_state_has_the_reported_error(loop: ClosedLoop, consts) -> None:
    at = consts.eps_m_at
    out = loop.evaluate(
        np.array([at["t"]]), np.array([at["e"]]), np.array([at["de"]]), np.zeros(21), np.zeros((1, 3)),
        np.array(consts.W), beta=0.0,
    )  # fmt: skip
    assert float(np.linalg.norm(out["eps"])) == pytest.approx(consts.eps_m, rel=1e-12)
    assert np.all(np.abs(at["e"]) <= DOM.e_max) and np.all(np.abs(at["de"]) <= DOM.de_max)


def test_the_local_search_improves_on_the_samples(loop: ClosedLoop, consts) -> None:
    """With search starts the worst error is above the sampled one; with none it is the sampled one."""
    assert consts.eps_m > consts.eps_m_sample
    plain = uub_constants(loop, DOM, seed=4, search_starts=0)
    assert plain.eps_m == plain.eps_m_sample == pytest.approx(consts.eps_m_sample, rel=1e-12)


def test_derived_constants_follow_their_formulas(consts) -> None:
    """eta1 = k Wm^2 / (4 lambda_min(K)), eta2 = Wm = ||W||_F, beta = eps_m + b_d (Sec. 2.4)."""
    g_k, g_K = 0.01, 25.0
    Wm = float(np.linalg.norm(consts.W))
    assert consts.Wm == pytest.approx(Wm, rel=1e-15) and consts.eta2 == consts.Wm
    assert consts.eta1 == pytest.approx(g_k * Wm**2 / (4 * g_K), rel=1e-15)
    assert consts.beta_proof == pytest.approx(consts.eps_m + consts.b_d, rel=1e-15)
    assert consts.b_d == pytest.approx(0.5 * np.sqrt(3), rel=1e-15)
    assert consts.lambda_min_K == g_K
    assert consts.beta_range == FuzzyGain().beta_range(0.5)
    assert consts.domain["e_max"] == DOM.e_max and consts.seed == 4


def test_the_basis_condition_is_that_of_the_activations(loop: ClosedLoop, consts) -> None:
    t, e, de = DOM.sample(int(DOM.samples), np.random.default_rng(4))
    H = loop.evaluate(t, e, de, np.zeros(21), np.zeros((t.size, 3)), np.zeros(21), beta=0.0)["h"]
    sv = np.linalg.svd(H, compute_uv=False)
    assert consts.basis_condition == pytest.approx(sv[0] / sv[-1], rel=1e-6)
    assert consts.basis_rank == int(np.sum(sv > DOM.fit_rcond * sv[0]))


def test_disturbance_bound_per_scenario() -> None:
    assert disturbance_bound(Scenario(), 3) == pytest.approx(0.5 * np.sqrt(3))
    assert disturbance_bound(Scenario(disturbance_amplitude=0.2), 3) == pytest.approx(0.2 * np.sqrt(3))
    assert disturbance_bound(Scenario(disturbance="none"), 3) == 0.0


# ---------------------------------------------------------------- the fuzzy gain


def test_beta_range_is_the_scanned_extremes_times_K2() -> None:
    f = FuzzyGain()
    c = f.centroid(np.linspace(0, 1, 4001))
    for K2 in (0.5, 2.0):
        lo, hi = f.beta_range(K2)
        assert lo == pytest.approx(K2 * c.min(), abs=1e-6) and hi == pytest.approx(K2 * c.max(), abs=1e-6)
    assert f.beta_range(2.0)[1] == pytest.approx(4 * f.beta_range(0.5)[1], rel=1e-12)
    assert 0.45 < f.beta_range(0.5)[1] < 0.5 and 0.0 < f.beta_range(0.5)[0] < 0.05


def test_beta_scales_with_its_gains() -> None:
    f = FuzzyGain()
    assert f.beta(0.3, K1=1.0, K2=2.0) == pytest.approx(4 * f.beta(0.3, K1=1.0, K2=0.5), rel=1e-12)
    assert f.beta(0.3, K1=2.0, K2=0.5) == pytest.approx(f.beta(0.6, K1=1.0, K2=0.5), rel=1e-12)
    assert f.beta(0.3, K1=0.5, K2=0.5) == pytest.approx(f.beta(0.15, K1=1.0, K2=0.5), rel=1e-12)  # K1 multiplies
    assert f.beta(0.3, K1=0.5) != pytest.approx(f.beta(0.3, K1=1.0), rel=1e-3)
    assert f.beta(5.0) == pytest.approx(f.beta(1.0), rel=1e-12)  # input clipped to [0, 1]


def test_no_rule_fires_gives_zero() -> None:
    """With narrow input triangles there are gaps where no rule fires: the output is 0, not NaN."""
    narrow = FuzzyGain(input_half_widths=(0.01,) * 7)
    u = np.array([1 / 12, 0.25, 5 / 12])  # between peaks k/6, more than 0.01 from each
    assert np.all(narrow.centroid(u) == 0.0)
    assert narrow.centroid(np.array([0.5]))[0] == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("which", ["input_peaks", "output_peaks"])
def test_peaks_must_increase_on_each_side(which: str) -> None:
    """Either side's peaks out of order is refused on its own (the other side in order)."""
    bad = (0.0, 2 / 6, 1 / 6, 3 / 6, 4 / 6, 5 / 6, 1.0)
    with pytest.raises(ParameterError, match="increase"):
        FuzzyGain(**{which: bad})


@pytest.mark.parametrize("which", ["input_half_widths", "output_half_widths"])
def test_widths_must_be_positive(which: str) -> None:
    with pytest.raises(ParameterError, match="> 0"):
        FuzzyGain(**{which: (1 / 6,) * 6 + (0.0,)})


def test_numpy_table_is_the_exact_centroid_at_its_knots() -> None:
    f = FuzzyGain(table_points=101)
    u, c = f.numpy_table()
    assert u.shape == (101,) and u[0] == 0.0 and u[-1] == 1.0
    np.testing.assert_allclose(c, f.centroid(u), rtol=0, atol=0)


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_bad_seeds_are_refused(loop: ClosedLoop, seed) -> None:
    from assc_verify.errors import OptionError

    with pytest.raises(OptionError):
        uub_constants(loop, DOM, seed=seed)


def test_the_domain_accepts_its_documented_range_and_no_more() -> None:
    """docs/assumptions.md: |e_i| bounds up to pi rad, |de_i| bounds up to 20 rad/s."""
    from assc_verify.errors import OptionError

    Domain(e_max=float(np.pi), de_max=20.0)
    for kw in ({"e_max": float(np.pi) * (1 + 1e-9)}, {"de_max": 20.000001}):
        with pytest.raises(OptionError):
            Domain(**kw)


def test_negative_fuzzy_inputs_are_clipped_to_zero() -> None:
    f = FuzzyGain()
    np.testing.assert_array_equal(f.centroid(np.array([-0.5, -3.0])), f.centroid(np.array([0.0, 0.0])))


def test_beta_is_a_float_for_a_scalar_and_an_array_for_an_array() -> None:
    f = FuzzyGain()
    assert type(f.beta(0.3)) is float
    out = f.beta(np.array([0.1, 0.3]))
    assert isinstance(out, np.ndarray) and out.shape == (2,)
    assert out[1] == f.beta(0.3)


def test_beta_defaults_are_the_papers_gains() -> None:
    """K1 = 1 and K2 = 0.5 (Sec. 3.1) when not given."""
    f = FuzzyGain()
    for x in (0.05, 0.3, 0.8):
        assert f.beta(x) == f.beta(x, K1=1.0, K2=0.5)
    assert f.beta_range() == f.beta_range(0.5)


def test_a_weakly_firing_rule_still_sets_the_output() -> None:
    """A rule that fires at 0.1 % (input just inside a narrow triangle) gives its own output's centroid,
    not zero: a small aggregate is still an aggregate."""
    narrow = FuzzyGain(input_half_widths=(0.01,) * 7)
    assert narrow.centroid(np.array([0.5 + 0.00999]))[0] == pytest.approx(0.5, abs=1e-9)
    assert narrow.centroid(np.array([4 / 6 - 0.00999]))[0] == pytest.approx(4 / 6, abs=1e-3)


@pytest.mark.parametrize("n", [6, 8])
def test_seven_rules_exactly(n: int) -> None:
    with pytest.raises(ParameterError, match="7 finite numbers"):
        FuzzyGain(input_peaks=tuple(np.linspace(0, 1, n)))
    with pytest.raises(ParameterError, match="7 finite numbers"):
        FuzzyGain(output_half_widths=(0.1,) * n)


@pytest.mark.parametrize("which", ["input_peaks", "output_peaks"])
def test_repeated_peaks_are_refused(which: str) -> None:
    with pytest.raises(ParameterError, match="increase"):
        FuzzyGain(**{which: (0.0, 1 / 6, 1 / 6, 3 / 6, 4 / 6, 5 / 6, 1.0)})


def test_using_a_fuzzy_gain_changes_neither_its_equality_nor_its_repr() -> None:
    """The fast engine keys its compiled code by the fuzzy shapes' repr: filling the lookup-table
    cache must not change it, nor make two equal gains unequal. Bundles are frozen."""
    import dataclasses

    used, fresh = FuzzyGain(), FuzzyGain()
    before = repr(used)
    used.casadi_table()
    used.numpy_table()
    assert repr(used) == before == repr(fresh) and used == fresh
    with pytest.raises(dataclasses.FrozenInstanceError):
        used.resolution = 5  # type: ignore[misc]


# ----------------------------------------------------------------------------- the domain and the search
def test_the_domain_samples_fill_its_box() -> None:
    d = Domain(e_max=0.03, de_max=0.4)
    t, e, de = d.sample(4000, np.random.default_rng(1))
    assert 0 <= t.min() < 0.02 * d.t_max and 0.98 * d.t_max < t.max() <= d.t_max
    for x, top in ((e, d.e_max), (de, d.de_max)):
        assert x.shape == (4000, 3)
        assert np.all(np.abs(x) <= top)
        assert np.all(x.min(axis=0) < -0.95 * top) and np.all(x.max(axis=0) > 0.95 * top)


def test_the_domain_clips_each_coordinate_to_its_own_bound() -> None:
    d = Domain(e_max=0.03, de_max=0.4)
    t, e, de = d.clip(np.array([-5.0, -1.0, 0.01, 1.0, -9.0, 0.1, 9.0]))
    assert t == 0.0 and np.array_equal(e, [-0.03, 0.01, 0.03]) and np.array_equal(de, [-0.4, 0.1, 0.4])
    t, e, de = d.clip(np.array([99.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert t == d.t_max
    lo, hi = d.bounds()
    assert np.array_equal(lo, [0.0, -0.03, -0.03, -0.03, -0.4, -0.4, -0.4])
    assert np.array_equal(hi, [d.t_max, 0.03, 0.03, 0.03, 0.4, 0.4, 0.4])


def test_the_domain_spans_the_reference_run() -> None:
    assert Domain().t_max == Scenario().duration


def test_numerical_settings_of_the_domain_are_not_swept() -> None:
    from assc_verify.claims.assumptions import assumptions

    swept = {a.name for a in assumptions()}
    assert {"domain.e_max", "domain.de_max"} <= swept
    assert not {"domain.samples", "domain.fit_rcond"} & swept


def test_results_are_frozen_and_compare_by_value(consts) -> None:
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        DOM.e_max = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        consts.eps_m = 0.0  # type: ignore[misc]
    again = type(consts)(**consts.to_dict())  # rebuilt from its dictionary
    assert again == consts and np.array_equal(again.W_array, consts.W_array)
    assert "W_array" not in repr(consts) and consts.W_array.shape == (21,)


def test_psi_rms_is_the_rms_of_psi_over_the_sample(loop: ClosedLoop, consts) -> None:
    t, e, de = DOM.sample(int(DOM.samples), np.random.default_rng(4))
    out = loop.evaluate(t, e, de, np.zeros(21), np.zeros((t.size, 3)), np.zeros(21))
    assert consts.psi_rms == pytest.approx(float(np.sqrt(np.mean(np.sum(out["psi"] ** 2, axis=1)))), rel=1e-12)


def test_the_search_starts_from_the_worst_samples_and_keeps_the_largest(loop: ClosedLoop, consts) -> None:
    t, e, de = DOM.sample(int(DOM.samples), np.random.default_rng(4))
    out = loop.evaluate(t, e, de, np.zeros(21), np.zeros((t.size, 3)), np.array(consts.W))
    resid = np.sort(np.linalg.norm(out["eps"], axis=1))[::-1]
    assert consts.search_starts == 5 and len(consts.search_found) == 5
    assert np.allclose(consts.search_from, resid[:5], rtol=1e-10)
    assert consts.eps_m == max(consts.eps_m_sample, *consts.search_found)
    assert all(f >= s * (1 - 1e-12) for f, s in zip(consts.search_found, consts.search_from, strict=True))


def test_the_loop_and_domain_passed_in_are_the_ones_used() -> None:
    import dataclasses

    from assc_verify.control import ASSC

    small = Domain(samples=400)
    strong = ClosedLoop(ASSC(gains=dataclasses.replace(ASSC().gains, K=50.0)), robot=scorbot())
    c = uub_constants(loop=strong, domain=small, scenario=Scenario(disturbance="none"), seed=2, search_starts=1)
    assert c.lambda_min_K == 50.0 and c.domain["samples"] == 400 and c.b_d == 0.0 and c.seed == 2
    default = uub_constants(ClosedLoop(robot=scorbot()), domain=small, search_starts=0)
    assert default.lambda_min_K == 25.0 and default.search_found == [] and default.eps_m == default.eps_m_sample
    assert default.seed == 0
    with pytest.raises(OptionError):
        uub_constants(ClosedLoop(robot=scorbot()), domain=small, search_starts=-1)
    with pytest.raises(ArgumentTypeError, match="ClosedLoop"):
        uub_constants(None, domain=small)  # type: ignore[arg-type]  # no default loop: it names its robot


def test_a_disturbance_name_built_at_run_time_is_recognised() -> None:
    """Names from the command line are new string objects; the comparison must be by value."""
    name = "".join(["no", "ne"])
    assert disturbance_bound(Scenario(disturbance=name), 3) == 0.0


def test_constants_from_a_dictionary_without_the_search_read_as_no_search(consts) -> None:
    old = {k: v for k, v in consts.to_dict().items() if not k.startswith("search")}
    c = type(consts)(**old)
    assert c.search_starts == 0 and c.search_from == [] and c.search_found == []
