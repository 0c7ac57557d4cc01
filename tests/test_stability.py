"""Stability verification: the exact dL/dt against finite differences, property tests of the theorem,
the displayed derivation steps, and the sampled-data limit by two routes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, target
from hypothesis import strategies as st

from assc_verify.control import make_controller
from assc_verify.control.ops import NUMPY
from assc_verify.robots.scorbot.closed_form import coriolis_matrix, friction, gravity, mass_matrix
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.reference import paper_circle
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.stability import ClosedLoop, corrected_eta1, derivation_checks, find_counterexample, uub_constants
from assc_verify.stability.sampled import linearised_limit, spectral_radius

_LOOP = ClosedLoop(robot=scorbot())
_C = uub_constants(_LOOP, seed=0)
_ETA1_FUZZY = corrected_eta1(_C, _C.beta_range[0])


def _reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from assc_verify.robots.scorbot.reference import circle_reference_function, circle_vector

    f = circle_reference_function()
    out = f(t, circle_vector(paper_circle()), PaperParameters().as_vector(), -1.0)
    return tuple(np.asarray(o).ravel() for o in out)  # type: ignore[return-value]


_ASSC = make_controller("assc")


def _L(phi, dphi, W_hat, t, c=_ASSC) -> float:
    phid, dphid, ddphid = _reference(t)
    ops = NUMPY.with_model(PaperDynamics())
    _, _, ex = c.law(ops, c.gain_values(c.gain_vector()), phi, dphi, (phid, dphid, ddphid), W_hat, ops.dynamics.nominal)
    s = ex["s"]
    Wt = _C.W_array - W_hat
    return 0.5 * s @ mass_matrix(phi) @ s + 0.5 * Wt @ Wt / c.gains.F


def test_exact_dLdt_against_finite_differences_along_the_flow() -> None:
    """dL/dt from the CasADi closed loop vs (L(t+h) - L(t-h)) / 2h with the state moved by an RK4 step of the
    true dynamics (NumPy law, NumPy eq. 18).  The loop is stiff (eigenvalues ~ -1e4 1/s), so h = 1e-7 s keeps the
    truncation error (third derivative of L times h^2 / 6) near 1e-6; tolerance 1e-5 relative.  The switching
    term is constant over the step because no component of s is near 0."""
    c = make_controller("assc")
    p = PaperParameters()
    rng = np.random.default_rng(5)
    t0, e, de = 12.3, np.array([0.01, -0.008, 0.012]), np.array([0.05, 0.1, -0.03])
    W_hat = _C.W_array + 0.3 * rng.normal(size=21)
    tau_d = np.array([0.2, -0.3, 0.1])
    r = _LOOP.evaluate(np.array([t0]), e[None], de[None], W_hat[None], tau_d[None], _C.W_array)
    assert np.abs(r["s"]).min() > 1e-2  # off the switching surfaces, so sgn(s) is constant over the step
    phid, dphid, _ = _reference(t0)

    def flow(t, phi, dphi, W):
        ref = _reference(t)
        tau, dW, _ = c.law(
            NUMPY.with_model(PaperDynamics()), c.gain_values(c.gain_vector()), phi, dphi, ref, W, p.as_vector()
        )
        M = mass_matrix(phi)
        ddphi = np.linalg.solve(M, tau - tau_d - coriolis_matrix(phi, dphi) @ dphi - gravity(phi) - friction(dphi))
        return dphi, ddphi, dW

    def step(h):
        phi, dphi, W = phid - e, dphid - de, W_hat.copy()
        k1 = flow(t0, phi, dphi, W)
        k2 = flow(t0 + h / 2, *(x + h / 2 * k for x, k in zip((phi, dphi, W), k1, strict=True)))
        k3 = flow(t0 + h / 2, *(x + h / 2 * k for x, k in zip((phi, dphi, W), k2, strict=True)))
        k4 = flow(t0 + h, *(x + h * k for x, k in zip((phi, dphi, W), k3, strict=True)))
        return [
            x + h / 6 * (a + 2 * b + 2 * cc + d) for x, a, b, cc, d in zip((phi, dphi, W), k1, k2, k3, k4, strict=True)
        ]

    h = 1e-7
    Lp = _L(*step(h), t0 + h)
    Lm = _L(*step(-h), t0 - h)
    fd = (Lp - Lm) / (2 * h)
    assert r["dLdt"][0] == pytest.approx(fd, rel=1e-5)
    assert r["L"][0] == pytest.approx(_L(phid - e, dphid - de, W_hat, t0), rel=1e-12)


def test_constants_are_consistent() -> None:
    c = _C
    assert c.Wm == pytest.approx(np.linalg.norm(c.W_array))
    assert c.eps_m >= c.eps_m_sample > 0
    assert c.b_d == pytest.approx(0.5 * np.sqrt(3))
    assert c.eta1 == pytest.approx(0.01 * c.Wm**2 / 100.0) and c.eta2 == c.Wm
    assert c.beta_range[1] < c.beta_proof  # the fuzzy beta never reaches what the proof needs


state = st.tuples(
    st.floats(0, 50), st.tuples(*[st.floats(-0.02, 0.02)] * 3), st.tuples(*[st.floats(-0.2, 0.2)] * 3),
    st.lists(st.floats(-1, 1), min_size=21, max_size=21), st.floats(0, 20), st.tuples(*[st.floats(-0.5, 0.5)] * 3),
)  # fmt: skip


def _dLdt(x, beta):
    t, e, de, d, scale, tau_d = x
    d = np.asarray(d)
    Wt = scale * d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else np.zeros(21)
    r = _LOOP.lyapunov(
        np.array([t]), np.array([e]), np.array([de]), (_C.W_array - Wt)[None], np.array([tau_d]), _C.W_array, beta
    )
    return float(r["s_norm"][0]), float(r["Wt_norm"][0]), float(r["dLdt"][0])


@given(state)
def test_property_decrease_above_eta1_with_the_proofs_beta(x) -> None:
    """Claim 3a, its ||s|| branch: beta = eps_m + b_d, ||s|| > eta1 => dL/dt < 0."""
    s, _, v = _dLdt(x, _C.beta_proof)
    target(v)
    if s > _C.eta1:
        assert v < 0


@given(state)
def test_property_decrease_above_the_corrected_bound_with_the_fuzzy_beta(x) -> None:
    """Claim 3c: the corrected bound eta1' for the controller the paper runs."""
    s, _, v = _dLdt(x, None)
    target(v)
    if s > _ETA1_FUZZY:
        assert v < 0


def test_the_paper_claim_fails_for_the_fuzzy_beta_and_the_counterexample_is_real() -> None:
    """The library's search finds ||s|| > eta1 with dL/dt > 0 for the fuzzy beta; re-evaluated independently."""
    ce = find_counterexample(_LOOP, _C, beta=None, region="corrected", eta1=_C.eta1, examples=150)
    assert ce is not None and ce.s_norm > _C.eta1 and ce.dLdt > 0
    assert ce.Wt_norm == 0.0  # shrunk to W_hat = W
    r = _LOOP.evaluate(np.array([ce.t]), np.array([ce.e]), np.array([ce.de]), _C.W_array[None], np.array([ce.tau_d]),
                       _C.W_array)  # fmt: skip
    assert r["dLdt"][0] == pytest.approx(ce.dLdt, rel=1e-9)
    assert ce.s_norm < _ETA1_FUZZY


def test_no_counterexample_above_the_corrected_bound() -> None:
    assert find_counterexample(_LOOP, _C, beta=None, region="corrected", eta1=_ETA1_FUZZY, examples=300) is None


def test_derivation_steps() -> None:
    eq = derivation_checks(_LOOP, _C, n=500)
    assert eq["4"].holds_as_printed
    assert not eq["10"].holds_as_printed and eq["10"].corrected_holds
    assert not eq["14"].holds_as_printed and eq["14"].corrected_holds
    assert eq["15"].holds_as_printed and eq["15"].corrected_holds


def test_sampled_loop_is_stable_fast_and_unstable_at_the_papers_period() -> None:
    from assc_verify.trajectory import sample_trajectory

    pts = sample_trajectory(duration=50.0, rate=4 / 50.0, robot=scorbot()).phi[:2]
    c = make_controller("assc")
    assert spectral_radius(c, 1e-4, scorbot(), pts) < 1.0
    assert spectral_radius(c, 1e-2, scorbot(), pts) > 10.0
    lim = linearised_limit(c, points=2, robot=scorbot())
    assert 2e-4 < lim < 1e-3


def test_the_linearised_limit_on_another_robot_is_the_bisections_edge() -> None:
    """On the two-link arm (its own dynamics model and reference): the limit found by bisection has a spectral
    radius below 1 and a period 1e-6 s longer one above it, at the robot's own frozen points; a table is not a
    robot."""
    from assc_verify.errors import ArgumentTypeError
    from assc_verify.robot import load_robot
    from assc_verify.stability.sampled import reference_points

    from conftest import REPO

    two = load_robot(REPO / "urdf" / "two_link_planar.urdf")
    c = make_controller("assc")
    pts = reference_points(2, two)
    assert pts.shape == (2, 2)
    lim = linearised_limit(c, two, points=2)
    assert 1e-6 < lim < 0.02
    assert spectral_radius(c, lim, two, pts) < 1.0 <= spectral_radius(c, lim + 1e-6, two, pts)
    with pytest.raises(ArgumentTypeError, match="robot"):
        spectral_radius(c, 1e-3, PaperParameters(), pts)


def test_the_simulated_limit_on_the_compiled_engine_is_the_reference_engines() -> None:
    """Two independent computations of the sampled-data limit on the two-link arm (ASSC with the paper's gains,
    0.3 s): the bisection on the compiled engine, its ends confirmed on the reference engine, against the
    bisection on the reference engine throughout. They must give the same two periods exactly (both are
    multiples of the step)."""
    from assc_verify.robot import load_robot
    from assc_verify.stability.sampled import simulated_limit

    from conftest import REPO

    two, c = load_robot(REPO / "urdf" / "two_link_planar.urdf"), make_controller("assc")
    kw = {"horizon": 0.3, "step": 1e-4, "max_period": 0.01, "robot": two}
    fast = simulated_limit(c, **kw)  # type: ignore[arg-type]
    slow = simulated_limit(c, search="reference", **kw)  # type: ignore[arg-type]
    assert fast[2] == "compiled" and slow[2] == "reference"
    assert fast[:2] == slow[:2] and 0 < fast[0] < fast[1] < 0.01


def test_a_compiled_limit_the_reference_engine_does_not_confirm_is_not_kept(monkeypatch) -> None:
    """The confirmation objects: with the compiled engine's verdicts made wrong (every period stable), its
    bisection ends at the top, the reference engine finds that period unstable, and the limit comes from the
    reference engine's own bisection (the same as without the fault)."""
    from assc_verify.robot import load_robot
    from assc_verify.stability import sampled

    from conftest import REPO

    two, c = load_robot(REPO / "urdf" / "two_link_planar.urdf"), make_controller("assc")
    kw = {"horizon": 0.3, "step": 1e-4, "max_period": 0.01, "robot": two}
    honest = sampled.simulated_limit(c, search="reference", **kw)  # type: ignore[arg-type]
    real = sampled.stable_run

    def lying(controller, period, base, e_tol, robot, engine="reference"):  # type: ignore[no-untyped-def]
        return True if engine == "compiled" else real(controller, period, base, e_tol, robot, engine)

    monkeypatch.setattr(sampled, "stable_run", lying)
    lo, hi, search = sampled.simulated_limit(c, **kw)  # type: ignore[arg-type]
    assert search == "reference" and (lo, hi) == honest[:2] and hi < 0.01
    from assc_verify.errors import OptionError

    with pytest.raises(OptionError, match="search"):
        sampled.simulated_limit(c, search="gpu", **kw)  # type: ignore[arg-type]


def test_stability_cli_json_and_bad_input(capsys) -> None:
    import json

    from assc_verify.cli import main

    code = main(["stability", "--examples", "40", "--skip-sampled", "--json", "--e-max", "0.01"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in (
        "Wm",
        "eps_m",
        "b_d",
        "beta_range",
        "eta1",
        "eta2",
        "paper_claim_holds",
        "fuzzy_beta_claim_holds",
        "counterexample",
        "corrected_eta1",
        "equations",
        "max_stable_sample_time_s",
    ):
        assert key in d
    assert set(d["equations"]) == {"4", "10", "14", "15"} and d["constants"]["domain"]["e_max"] == 0.01
    for argv in (["stability", "--examples", "0"], ["stability", "--e-max", "-1"]):
        with pytest.raises(SystemExit) as info:
            raise SystemExit(main(argv))
        assert info.value.code == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1


_SEARCH = """
{pre}
import contextlib
from assc_verify.stability import search
from assc_verify.stability.constants import uub_constants
from assc_verify.stability.lyapunov import ClosedLoop
from assc_verify.plugins import resolve
{neutral}
loop = ClosedLoop(robot=resolve("scorbot"))
c = uub_constants(loop, None, seed=0)
r = search.find_counterexample(loop, c, beta=None, region="corrected", eta1=c.eta1, examples=300, seed=0)
from hypothesis.internal.conjecture import providers
print(repr(r.s_norm), providers._get_local_constants.__name__)
"""


def test_the_search_does_not_depend_on_which_modules_are_imported() -> None:
    """The same search in two fresh processes, one of which first imports the report (and with it most of
    the library): hypothesis collects constants from imported local modules, which once moved the
    shrunk state from ||s|| = 0.00674 to 0.0183.  Both must print the same state, exactly, and the
    collection must be back in place after the search."""
    import subprocess
    import sys

    def run(pre: str, neutral: str = "") -> str:
        code = _SEARCH.format(pre=pre, neutral=neutral)
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout

    plain, after_report = run(""), run("import assc_verify.report.document, assc_verify.report.sections")
    assert plain == after_report
    assert plain.split()[1] == "_get_local_constants"  # the original is restored


def test_the_sampled_radius_figure_draws_the_computed_curve(tmp_path, monkeypatch) -> None:
    """The figure plots the stability result's curve (no computation of its own): the line it draws
    is the data it was given."""
    import matplotlib.pyplot as plt

    from assc_verify.report import figures

    data = {"assc": {"radius_periods": [1e-4, 1e-3, 1e-2], "radius_curve": [0.5, 0.9, 28.5]}}
    captured = {}
    original = plt.Figure.savefig

    def keep(fig, *a, **k):  # noqa: ANN001, ANN002, ANN003, ANN202
        captured["lines"] = [ln.get_xydata().tolist() for ln in fig.axes[0].get_lines()]
        return original(fig, *a, **k)

    monkeypatch.setattr(plt.Figure, "savefig", keep)
    out = figures.sampled_radius(data, tmp_path / "r.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert captured["lines"][0] == [[1e-4, 0.5], [1e-3, 0.9], [1e-2, 28.5]]
