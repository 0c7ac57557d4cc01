"""The weights and the approximation error over a long horizon (stability.horizon) and the claim that reads them
(stab.uub_practice).

Two computations that must agree, and their tolerance: the horizon's per-seed numbers and the same numbers taken
directly from a run of ``simulate`` with numpy (to 1e-12 relative: the same deterministic run); the claim's margin
and log(growth x early / late) of the seeds' means (1e-12).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from assc_verify.claims import CONFIRMED, NOT_CHECKABLE, REFUTED, stability
from assc_verify.claims.rules import ClaimRules
from assc_verify.errors import OptionError
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.stability.horizon import LongHorizon, SeedHorizon, long_horizon


@pytest.fixture(scope="module")
def short():
    return long_horizon(300.0, (0, 1, 2), workers=2, robot=scorbot())


def test_the_horizons_numbers_are_the_runs(short) -> None:
    from assc_verify.control import make_controller
    from assc_verify.simulation.metrics import psi_true
    from assc_verify.simulation.run import simulate
    from assc_verify.simulation.scenario import Scenario

    ctrl = make_controller("assc")
    res = simulate(ctrl, Scenario(duration=300.0, seed=1), robot=scorbot()).result
    wn = np.linalg.norm(res.W, axis=1)
    approx = np.linalg.norm(psi_true(res, ctrl.gains.L2, robot=scorbot()) - res.signals["psi_hat"], axis=1)
    early, late, fit = (res.t >= 100) & (res.t < 200), res.t >= res.t[-1] - 100, res.t >= 100
    s = short.seeds[1]
    assert s.seed == 1 and not s.diverged
    assert s.weights_early == pytest.approx(wn[early].max(), rel=1e-12)
    assert s.weights_late == pytest.approx(wn[late].max(), rel=1e-12)
    assert s.approx_late == pytest.approx(approx[late].max(), rel=1e-12)
    assert s.drift_per_100s == pytest.approx(100 * np.polyfit(res.t[fit], wn[fit], 1)[0], rel=1e-12)
    assert short.drift_mean == pytest.approx(np.mean([r.drift_per_100s for r in short.seeds]), rel=1e-12)
    lo, hi = short.drift_interval
    assert lo <= short.drift_mean <= hi
    assert max(s.approximation) == pytest.approx(approx.max(), rel=1e-12)  # the curve keeps each second's max


def _horizon(rows: list[tuple[float, float, float, float]]) -> LongHorizon:
    seeds = tuple(SeedHorizon(k, [], [], [], 0.0, *r, False) for k, r in enumerate(rows))
    return LongHorizon(1000.0, 100.0, 100.0, seeds, 0.0, None, 0.0)


def test_the_claim_judges_growth_against_the_seeds_spread(short) -> None:
    """Late levels at 1.2 times the early ones hold under growth 1.5; at 2 times they do not; at 1.5 times on
    average but from 1.1 to 1.9 by the seed the difference is inside the spread (not checkable); without the
    long runs the claim is not judged."""
    spec = stability.PART.claim("stab.uub_practice")
    ev = type("Ev", (), {})()
    ev.horizon = _horizon([(1.0, 1.2, 0.1, 0.12)] * 4)
    j = spec.judge(ev, ClaimRules())
    assert j.verdict == CONFIRMED and j.margin == pytest.approx(math.log(1.5 / 1.2), rel=1e-12)
    ev.horizon = _horizon([(1.0, 2.0, 0.1, 0.12)] * 4)
    assert spec.judge(ev, ClaimRules()).verdict == REFUTED
    ev.horizon = _horizon([(1.0, x, 0.1, 0.1) for x in (1.1, 1.9, 1.2, 1.8)])
    assert spec.judge(ev, ClaimRules()).verdict == NOT_CHECKABLE
    ev.horizon = None
    assert spec.judge(ev, ClaimRules()) is None
    ev.horizon = short
    assert spec.judge(ev, ClaimRules()).verdict in (CONFIRMED, REFUTED, NOT_CHECKABLE)


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [({"duration": 250.0}, "duration"), ({"seeds": ()}, "seeds"), ({"window": -1.0}, "window")],
)
def test_a_horizon_too_short_or_without_seeds_is_refused_by_name(kwargs, named) -> None:
    with pytest.raises(OptionError, match=named):
        long_horizon(**{"duration": 1000.0, **kwargs}, robot=scorbot())


def test_the_report_refuses_a_bad_horizon_before_any_job() -> None:
    from assc_verify.report import ReportOptions

    with pytest.raises(OptionError, match="horizon_duration"):
        ReportOptions(horizon_duration=50.0)
    assert dataclasses.replace(ReportOptions(), horizon_study=False, horizon_duration=50.0).horizon_study is False


def test_the_stability_section_shows_the_horizon_and_judges_the_claim(short, tmp_path) -> None:
    """The report's stability section draws the long runs, tabulates each seed's numbers as the horizon has
    them, and its claims table carries stab.uub_practice with the evidence sentence and the figure."""
    from assc_verify.report import ReportOptions
    from assc_verify.report.common import ReportContext
    from assc_verify.report.sections.stability import stability_section
    from assc_verify.robots.scorbot.robot import scorbot

    res = stability.evidence(examples=10, sampled=False, horizon=short)
    section = stability_section(ReportContext(tmp_path, ReportOptions(), lambda _m: None, scorbot()), res)
    assert (tmp_path / "stability_weights_horizon.png").stat().st_size > 10_000
    row = {c.id: c for c in section.claims}["stab.uub_practice"]
    assert row.figure == "stability_weights_horizon.png" and "over 300 s, mean over 3 disturbance seeds" in row.evidence
    assert "Searched, not certified" in row.evidence  # simulations, as every stab.* claim says of its numbers
    s = short.seeds[0]
    assert f"| 0 | {s.weights_early:.3g} / {s.weights_late:.3g} |" in section.markdown
    assert section.results["long_horizon"]["drift_per_100s_mean"] == short.drift_mean
