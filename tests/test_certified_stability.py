"""The certified UUB argument (:mod:`assc_verify.stability.certified`).

Two independent computations must agree in each test: the interval certificate (arb balls, branch and bound)
and the compiled closed loop's double-precision values at random states (every point value inside the
certified bounds, to 1e-12 relative), or hypothesis's search of the exact dL/dt (no counterexample inside the
certified decrease region).
"""

from __future__ import annotations

import numpy as np
import pytest

from assc_verify.certify.bnb import BoundResult
from assc_verify.errors import ArgumentTypeError, OptionError
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.stability import ClosedLoop, analyse, find_counterexample, uub_constants
from assc_verify.stability.certified import (
    certify_eps,
    certify_slice,
    certify_uub,
    counterexample_box,
    fuzzy_floor,
)

SLICE = (43.0, 45.0)  # around where the search's eps_m is attained (t = 43.97 s)


@pytest.fixture(scope="module")
def loop_constants():
    loop = ClosedLoop(robot=scorbot())
    return loop, uub_constants(loop)


@pytest.fixture(scope="module")
def eps_slice(loop_constants):
    loop, c = loop_constants
    return certify_eps(loop, c, t_range=SLICE, max_boxes=300)


@pytest.fixture(scope="module")
def result():
    """The stability analysis with the certificate, eps_m's branch and bound on a small budget."""
    return analyse(examples=60, sampled=False, certify=True, certify_boxes=300, robot=scorbot())


def test_the_certified_eps_bound_holds_at_random_states_of_its_slice(loop_constants, eps_slice) -> None:
    """||psi - W^T h|| from the compiled closed loop at 20,000 random states of the slice's (t, e, de) box (and at
    its 64 tube corners at 50 times) never exceeds the certified bound, nor does the Powell search's eps_m
    (attained inside the slice)."""
    loop, c = loop_constants
    dom = c.domain_spec()
    rng = np.random.default_rng(0)
    n = 20_000
    t = rng.uniform(*SLICE, n)
    e = rng.uniform(-dom.e_max, dom.e_max, (n, 3))
    de = rng.uniform(-dom.de_max, dom.de_max, (n, 3))
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    tc = np.repeat(np.linspace(*SLICE, 50), len(corners))
    cc = np.tile(corners, (50, 1))
    t = np.concatenate([t, tc])
    e = np.concatenate([e, dom.e_max * cc[:, :3]])
    de = np.concatenate([de, dom.de_max * cc[:, 3:]])
    z = np.zeros(loop.nw)
    out = loop.evaluate(t, e, de, z, np.zeros((len(t), 3)), c.W_array, beta=0.0)
    values = np.linalg.norm(out["eps"], axis=1)
    r = eps_slice
    assert values.max() <= r.bound * (1 + 1e-12)
    assert r.found <= r.bound
    assert SLICE[0] <= c.eps_m_at["t"] <= SLICE[1] and c.eps_m <= r.bound


def test_the_certificate_is_consistent_with_every_searched_counterexample(result) -> None:
    """Every hypothesis counterexample lies outside the certified decrease region (its ||s|| at most the certified
    eta1' of its gain), the searched corrected bound lies below the certified one, and every certified bound
    encloses its found value; with a certificate, stab.uub_certified is confirmed."""
    from assc_verify.claims import stability
    from assc_verify.claims.rules import ClaimRules

    cert = result.certified
    assert cert is not None and cert.certified
    for ce in (result.counterexample_fuzzy, result.counterexample_fuzzy_s_branch, result.corrected_counterexample):
        assert ce is None or ce.s_norm <= cert.eta1_fuzzy
    for ce in (result.counterexample_paper, result.corrected_counterexample_proof):
        assert ce is None or ce.s_norm <= cert.eta1_proof
    assert result.corrected_eta1 <= cert.eta1_fuzzy and result.constants.eta1 <= cert.eta1_proof
    assert cert.eps_m.found <= cert.eps_m.bound and result.constants.eps_m <= cert.eps_m.bound
    assert cert.skew.found <= cert.skew.bound and cert.beta_floor <= result.constants.beta_range[0]
    spec = {c.id: c for c in stability.CLAIMS}["stab.uub_certified"]
    assert spec.judge(result, ClaimRules()).verdict == "confirmed"


def test_no_state_with_s_above_the_certified_bound_fails_to_decrease(loop_constants, result) -> None:
    """hypothesis, targeted at large dL/dt along the exact closed loop with the fuzzy gain, finds no state of
    the domain with ||s|| above the certified eta1' where dL/dt >= 0 (200 examples), nor with the proof's
    beta at the certified beta condition above its certified eta1."""
    loop, c = loop_constants
    cert = result.certified
    assert find_counterexample(loop, c, beta=None, region="corrected", eta1=cert.eta1_fuzzy, examples=200) is None
    proof = find_counterexample(
        loop, c, beta=cert.beta_condition, region="corrected", eta1=cert.eta1_proof, examples=200
    )
    assert proof is None


def test_a_certificate_below_a_searched_counterexample_is_refuted(loop_constants, result) -> None:
    """Fed an eps_m 'bound' of zero, the chain's eta1' falls (it is computed, not assumed); a certificate whose
    eta1' lies below the ||s|| of the search's counterexample (the fuzzy gain's, at 0.0067) is refuted by the
    claim's rule, which compares the two."""
    import dataclasses

    from assc_verify.claims import stability
    from assc_verify.claims.rules import ClaimRules

    loop, c = loop_constants
    wrong = dataclasses.replace(result.certified.eps_m, bound=0.0, found=0.0, leaves=())
    assert certify_uub(loop, c, eps=wrong).eta1_fuzzy < result.certified.eta1_fuzzy
    ce = result.counterexample_fuzzy_s_branch
    assert ce is not None
    bad = dataclasses.replace(result.certified, eta1_fuzzy=0.5 * ce.s_norm)
    spec = {s.id: s for s in stability.CLAIMS}["stab.uub_certified"]
    assert spec.judge(dataclasses.replace(result, certified=bad), ClaimRules()).verdict == "refuted"
    assert spec.judge(result, ClaimRules()).verdict == "confirmed"


def test_the_counterexample_box_is_a_region_of_increase(loop_constants, result) -> None:
    """At 2,000 random states of the certified box (its corners among them) the compiled closed loop's dL/dt,
    with the fuzzy gain, is positive and ||s|| is above the paper's eta1, inside the box's certified
    enclosures."""
    loop, c = loop_constants
    box = result.certified.box
    assert box is not None and box.dLdt[0] > 0 and box.s_norm[0] > c.eta1 and box.radius > 0
    lo, hi = np.array(box.lower), np.array(box.upper)
    rng = np.random.default_rng(2)
    x = lo + (hi - lo) * rng.random((2000, lo.size))
    x[:2] = lo, hi
    n, nw = loop.n, loop.nw
    r = loop.lyapunov(x[:, 0], x[:, 1 : 1 + n], x[:, 1 + n : 1 + 2 * n], x[:, 1 + 2 * n : 1 + 2 * n + nw],
                      x[:, 1 + 2 * n + nw :], c.W_array, None)  # fmt: skip
    assert np.all(r["dLdt"] > 0) and np.all(r["s_norm"] > c.eta1)
    assert np.all(r["dLdt"] >= box.dLdt[0] * (1 - 1e-12)) and np.all(r["dLdt"] <= box.dLdt[1] * (1 + 1e-12))
    assert np.all(r["s_norm"] >= box.s_norm[0] * (1 - 1e-12)) and np.all(r["s_norm"] <= box.s_norm[1] * (1 + 1e-12))


def test_a_state_that_decreases_gets_no_box(loop_constants, result) -> None:
    """Around a state where dL/dt < 0 (the search's counterexample with its s scaled up tenfold, above the
    corrected bound), no box is certified."""
    import dataclasses

    loop, c = loop_constants
    ce = result.counterexample_fuzzy_s_branch
    far = dataclasses.replace(ce, de=[10 * v for v in ce.de])
    assert counterexample_box(loop, c, far, eta1=c.eta1) is None


def test_the_fuzzy_floor_is_below_every_gain_the_law_computes(loop_constants) -> None:
    """The certified floor of the fuzzy gain is at most the table's value at 10,001 points of u in [0, 1] (NumPy's
    interpolation of the same knots)."""
    loop, _ = loop_constants
    u, knots = loop.controller.fuzzy.numpy_table()
    values = loop.controller.gains.K2 * np.interp(np.linspace(0, 1, 10_001), u, knots)
    assert fuzzy_floor(loop) <= values.min() <= fuzzy_floor(loop) * (1 + 1e-9)


def test_bad_inputs_are_refused_by_name(loop_constants) -> None:
    loop, c = loop_constants
    cases = {
        "slice": (lambda: certify_slice(2, 2, 10, robot=scorbot()), "slice"),
        "slices": (lambda: certify_slice(0, 0, 10, robot=scorbot()), "slices"),
        "t_range": (lambda: certify_eps(loop, c, t_range=(10.0, 5.0), max_boxes=5), "t_range"),
        "t_range beyond the domain": (lambda: certify_eps(loop, c, t_range=(0.0, 60.0), max_boxes=5), "t_range"),
        "max_boxes": (lambda: certify_eps(loop, c, max_boxes=0), "max_boxes"),
        "certified_eps": (
            lambda: analyse(examples=1, sampled=False, certified_eps=[1.0], robot=scorbot()),
            "certified_eps",
        ),
    }
    for what, (call, option) in cases.items():
        with pytest.raises((OptionError, ArgumentTypeError)) as info:
            call()
        assert getattr(info.value, "option", getattr(info.value, "name", None)) == option, what
    ce = find_counterexample(loop, c, beta=None, region="corrected", eta1=c.eta1, examples=20)
    import dataclasses

    with pytest.raises(OptionError) as info:
        counterexample_box(loop, c, dataclasses.replace(ce, W_hat=[]), eta1=c.eta1)
    assert info.value.option == "counterexample"
    assert isinstance(certify_slice(0, 50, 3, robot=scorbot()), BoundResult)
