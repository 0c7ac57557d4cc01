"""The claims layer: each claim declared once, its rule a function of its part's Evidence, its sentence rendered
by the report; a claim of the user's own picked up by the command line, the sweep and the report.

Two computations that must agree, and their tolerance:
- the toy claim's margin as its rule computes it (from the evidence the sweep measures) and as arithmetic on the
  assumed values (0.1 N m - kappa1 g), to 1e-15 N m;
- the report's claim ids and the declared ones (exactly).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from assc_verify.claims import CONFIRMED, ClaimSpec, Inputs, Judgement, Part, parts
from assc_verify.claims.registry import load_part, register_part, unregister_part
from assc_verify.errors import ArgumentTypeError, OptionError, UserModelError

TOY = Path(__file__).resolve().parents[1] / "docs" / "examples" / "your_own_claim.py"
SPEC = f"{TOY}:PART"


@pytest.fixture
def toy():
    part = load_part(SPEC)
    yield part
    unregister_part("toy")


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "assc_verify.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


def test_every_claim_of_the_paper_is_declared_once_with_a_sentence() -> None:
    from assc_verify.report.sentences import SENTENCES, sentence_for

    ids = [cid for p in parts().values() for cid in p.claim_ids]
    # the report's 35 (stab.sampled only with the sampled-data study, stab.uub_practice with the long horizon,
    # stab.uub_certified with the certification)
    assert len(ids) == len(set(ids)) == 35
    assert all(cid.startswith(p.name + ".") for p in parts().values() for cid in p.claim_ids)
    assert all(sentence_for(cid) is not None for cid in ids)
    assert sentence_for("trajectory.ik") is SENTENCES["trajectory.ik"] and sentence_for("nope.claim") is None
    from assc_verify.claims.assumptions import value_table

    table = value_table()  # the assumptions and the stated values with a what-if range
    assert all(r in table for p in parts().values() for r in p.inputs)  # every name a claim reads is one of them


@pytest.mark.usefixtures("toy")
def test_a_claim_of_your_own_joins_the_cli_the_sweep_and_the_report(tmp_path, monkeypatch) -> None:
    # the command line lists it, from its file
    r = _cli("claims", "--part", SPEC, "--claims", "toy.*", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == [
        {"id": "toy.shoulder_gravity", "part": "toy", "quote": "kappa1 g < 0.1 N m",
         "where": "your own reading of eq. (18)", "reads": ["model.g"], "stated": [], "swept": True}
    ]  # fmt: skip
    # the sweep re-judges it over the range of what it reads, and its margin is the arithmetic's
    from assc_verify.robustness import sweep

    res = sweep("toy.*", samples=4, seed=0, serial=True, progress=False, figures=False)
    c = res.claim("toy.shoulder_gravity")
    assert [a.name for a in res.design.assumptions] == ["model.g"] and c.default_verdict == CONFIRMED and c.robust
    p = Inputs().paper()
    for point, result in zip(res.design.points(), res.results["toy"], strict=True):
        margin = result["claims"]["toy.shoulder_gravity"]["margin"]
        assert margin == pytest.approx(0.1 - p.kappa1 * point["model.g"], abs=1e-15)
    # the report judges it in a section of its own, in its claims table and in results.json (only the trajectory
    # section of the paper's runs here, to keep the test short)
    from assc_verify.report import ReportOptions, sections, write_report

    monkeypatch.setattr(sections, "SECTIONS", {"trajectory": sections.trajectory_section})
    summary = write_report(tmp_path / "report", ReportOptions(workers=1))
    d = json.loads(summary.results_json.read_text())
    row = {c["id"]: c for c in d["claims"]}["toy.shoulder_gravity"]
    assert row["verdict"] == CONFIRMED and f"torque = {p.kappa1 * p.g:.4g}" in row["evidence"]
    assert d["sections"]["user"]["toy"]["evidence"] == {"torque": p.kappa1 * p.g}
    assert "| toy.shoulder_gravity |" in summary.report_md.read_text()


def _judge_nothing(ev, rules):
    return "confirmed"


def test_the_registry_objects_to_a_part_it_cannot_use() -> None:
    spec = ClaimSpec("mine.x", "q", "w", (), lambda ev, rules: Judgement(CONFIRMED))
    with pytest.raises(ArgumentTypeError):
        register_part("mine")  # type: ignore[arg-type]
    with pytest.raises(OptionError, match="library's parts"):
        register_part(Part("sim", "t", (ClaimSpec("sim.x", "q", "w", (), spec.judge),), lambda *a, **k: None))
    with pytest.raises(OptionError, match="ids 'other.<name>'"):
        register_part(Part("other", "t", (spec,), lambda *a, **k: None))
    with pytest.raises(OptionError, match="ids 'sim2.<name>'"):  # so no part can take another's claim
        register_part(Part("sim2", "t", (ClaimSpec("sim.chattering", "q", "w", (), spec.judge),), lambda *a, **k: 0))
    with pytest.raises(OptionError, match="twice"):
        Part("mine", "t", (spec, spec), lambda *a, **k: None)
    with pytest.raises(OptionError, match="verdict"):
        Judgement("maybe")
    bad = Part("mine", "t", (ClaimSpec("mine.x", "q", "w", (), _judge_nothing),), lambda *a, **k: None)
    with pytest.raises(ArgumentTypeError, match="Judgement"):
        bad.judge_all(None)


def test_a_part_file_that_is_not_one_is_refused_in_one_line(tmp_path) -> None:
    (tmp_path / "broken.py").write_text("import nonexistent_module_xyz\n")
    (tmp_path / "empty.py").write_text("X = 1\n")
    with pytest.raises(UserModelError, match="part .*broken.py:PART: importing broken.py raised ModuleNotFoundError"):
        load_part(f"{tmp_path / 'broken.py'}:PART")
    with pytest.raises(UserModelError, match="defines no Part PART"):
        load_part(f"{tmp_path / 'empty.py'}:PART")
    r = _cli("claims", "--part", f"{tmp_path / 'empty.py'}:PART", cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "defines no Part PART" in r.stderr


def _sim_evidence(assc_seeds, asc_seeds):  # noqa: ANN001, ANN202
    from assc_verify.claims.simulation import ControllerStats, LoadPeaks, Pair, SimulationEvidence

    def stats(seeds):  # noqa: ANN001, ANN202
        m = [sum(s[k] for s in seeds) / len(seeds) for k in range(4)]
        return ControllerStats(*m, wall_s=0.0, per_seed=tuple(tuple(s) for s in seeds))

    return SimulationEvidence(
        weights_settle=5.0, weights_deviation=0.1, weights_band=0.1, approx_min=1e-2, approx_median=1e-2,
        assc=stats(assc_seeds), asc=stats(asc_seeds), n_seeds=len(assc_seeds), assc_better_after_fraction=0.5,
        settle=Pair(1.0, 2.0), settle_threshold=0.01, load=LoadPeaks(1e-3, 1e-3), convergence_time=10.0, cutoff=5.0,
    )  # fmt: skip


def test_a_difference_inside_the_seeds_spread_is_not_significant() -> None:
    """Two computations: the rule's verdict and margin from the seeds' means, and its interval from a bootstrap of
    the same seeds; where the interval contains zero the verdict is "not checkable" and the sentence says why,
    where it does not the verdict stands."""
    from assc_verify.claims import NOT_CHECKABLE, simulation
    from assc_verify.report.sentences import render

    rng = __import__("numpy").random.default_rng(0)
    # ASC's error after convergence 1 % above ASSC's on average, but +/- 30 % from seed to seed
    noisy_a = [(0.03, 1e-3, 100.0, 0.2)] * 8
    noisy_b = [(0.04, 1e-3 * (1.01 + 0.3 * (-1) ** k), 160.0, 0.9) for k in range(8)]
    j = simulation.PART.claim("sim.assc_tracks_better").judge(_sim_evidence(noisy_a, noisy_b), None)
    assert j.verdict == NOT_CHECKABLE and j.interval[0] <= 0 <= j.interval[1] and j.margin is not None
    row = {c.id: c for c in render(simulation.PART, _sim_evidence(noisy_a, noisy_b))}["sim.assc_tracks_better"]
    assert row.verdict == NOT_CHECKABLE and "not significant" in row.evidence
    clear_a = [(0.03, 1e-3 * (1 + 0.01 * x), 100.0, 0.2) for x in rng.normal(size=8)]
    clear_b = [(0.04, 3e-3 * (1 + 0.01 * x), 160.0, 0.9) for x in rng.normal(size=8)]
    j = simulation.PART.claim("sim.assc_tracks_better").judge(_sim_evidence(clear_a, clear_b), None)
    assert j.verdict == CONFIRMED and j.interval[0] > 0
    two = simulation.PART.claim("sim.assc_tracks_better").judge(_sim_evidence(noisy_a[:2], noisy_b[:2]), None)
    assert two.interval is None and two.verdict != NOT_CHECKABLE  # two seeds: no interval, the verdict stands


def test_the_load_change_is_judged_against_the_seeds_spread() -> None:
    """The load change's peaks averaged over the seeds: after the change 1.9 times the level before on average
    (the rule allows 2) but from 1.5 to 2.3 times by the seed is not significant; 1.2 times at every seed is
    confirmed, with the interval in the sentence.  Two computations: the margin and log(2 mean(before) /
    mean(after)) of the seeds' rows (1e-12)."""
    import dataclasses
    import math

    from assc_verify.claims import NOT_CHECKABLE, simulation
    from assc_verify.claims.rules import ClaimRules
    from assc_verify.claims.simulation import LoadPeaks
    from assc_verify.report.sentences import render

    base = _sim_evidence([(0.03, 1e-3, 100.0, 0.2)] * 4, [(0.04, 3e-3, 160.0, 0.9)] * 4)

    def with_load(rows):  # noqa: ANN001, ANN202
        before, after = (sum(r[k] for r in rows) / len(rows) for k in (0, 1))
        return dataclasses.replace(base, load=LoadPeaks(before, after, tuple(rows)))

    noisy = with_load([(1e-3, 1.5e-3), (1e-3, 2.3e-3), (1e-3, 1.6e-3), (1e-3, 2.2e-3)])
    j = simulation.PART.claim("sim.load_change").judge(noisy, ClaimRules())
    assert j.verdict == NOT_CHECKABLE and j.margin == pytest.approx(math.log(2 * 1e-3 / 1.9e-3), rel=1e-12)
    clear = with_load([(1e-3, 1.2e-3)] * 3 + [(1.1e-3, 1.32e-3)])
    row = {c.id: c for c in render(simulation.PART, clear)}["sim.load_change"]
    assert row.verdict == CONFIRMED and "95 % interval over the seeds" in row.evidence and "4 seeds" in row.evidence
