"""The verification report: files, claims and parameters, and verdicts that follow the computations."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from assc_verify.claims import CONFIRMED, model
from assc_verify.claims.model import ModelEvidence
from assc_verify.model.crosscheck import crosscheck
from assc_verify.params import PROVENANCES
from assc_verify.report import REFUTED, VERDICTS, ReportOptions, write_report
from assc_verify.report.sentences import render
from assc_verify.robots.scorbot.eq18_check import Eq18Model
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.robots.scorbot.urdf import load_scorbot


def model_claims(cc):
    """The model rows of a cross-check: the claims' rules (claims.model) and sentences (report.sentences)."""
    return render(model.PART, ModelEvidence(cc))


@pytest.fixture(scope="module")
def report_run(tmp_path_factory):
    """A small report (its results stored in a folder of its own), its progress lines and its options."""
    from assc_verify.robustness import sweep

    out = tmp_path_factory.mktemp("report")
    swept = tmp_path_factory.mktemp("robustness")  # a small sweep of the model claims for the robustness column
    sweep("model.*", samples=4, seed=1, serial=True, out=swept, settings={"model": {"samples": 200}}, progress=False)
    lines: list[str] = []
    opts = ReportOptions(
        samples=300, seed=1, batch_seeds=(0, 1, 2), stability_examples=120, sampled_study=False, robustness=swept,
        horizon_study=False, certify_boxes=150, store=tmp_path_factory.mktemp("store"),
    )  # fmt: skip
    summary = write_report(out, opts, lines.append)
    return summary, lines, opts


@pytest.fixture(scope="module")
def report(report_run):
    return report_run[:2]


def test_the_findings_are_generated_from_the_results(report) -> None:
    """findings.md states each claim's verdict and its evidence as results.json has them, and each swept claim's
    shares of verdicts as robustness.json has them; it states no threshold the sweep fitted."""
    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    text = summary.findings_md.read_text()
    for c in d["claims"]:
        assert f"- **{c['id']}** ({c['where']}): **{c['verdict']}**. {c['evidence']}" in text
    for c in d["robustness"]["claims"]:
        shares = ", ".join(f"{v} at {c['shares'][v]:.0%}" for v in VERDICTS if c["shares"].get(v))
        assert f"{'robust' if c['robust'] else 'fragile'} over 4 points ({shares})" in text
    s = d["summary"]
    assert f"{len(d['claims'])} claims checked: {s['confirmed']} confirmed, {s['refuted']} refuted" in text
    assert "most influential" not in text  # the sweep's rankings and fitted thresholds are left out


def test_the_readme_findings_are_the_generated_ones() -> None:
    """The README states no finding of its own: it points to docs/findings.md, which `assc-verify report
    --findings` writes; and that file's verdicts are the ones the claims' rules give today (the committed file
    against a report of the current code, the module's report of fewer samples and seeds, whose verdicts are the
    same)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    assert "docs/findings.md" in readme and "--findings docs/findings.md" in readme
    assert not re.search(r"\d+ ?% of the points", readme)  # a share of a sweep's points is a generated finding
    findings = (root / "docs" / "findings.md").read_text()
    assert findings.startswith("# Findings") and "do not edit" in findings


THRESHOLD_PATTERNS = (
    r"\d+(\.\d+)? ?% of (the )?(\d+ )?(design )?points",  # a share of a sweep's points
    r"\b(confirmed|refuted|holds?) (at|in|for) (about )?\d+(\.\d+)? ?%",  # ... at N % (of the points)
    r"\bflips? (at|when|with|once) [\w.]+ ?(=|<|>|\bis\b)",  # a flip point
    r"\b(when|where|once) [a-z]+\.[\w.]+ (exceeds|is above|is below|[<>]=?) ?(about )?\d",  # a threshold
    r"\b(when|where|once) (the )?[\w -]{3,40}? (exceeds|is above|is below) (about )?\d",  # in words
)
"""Sentences that state where a claim flips or how often it holds: only the generated findings may."""


def _hand_written_prose() -> dict[str, str]:
    """README.md, the docs but the generated findings, the examples and the notebooks' Markdown cells."""
    root = Path(__file__).resolve().parents[1]
    out = {"README.md": (root / "README.md").read_text()}
    for f in sorted((root / "docs").rglob("*")):
        if f.is_file() and f.suffix in (".md", ".py") and f.name != "findings.md":
            out[str(f.relative_to(root))] = f.read_text()
    for nb in sorted((root / "notebooks").glob("*.ipynb")):
        cells = json.loads(nb.read_text())["cells"]
        out[str(nb.relative_to(root))] = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    return out


def threshold_sentences(text: str) -> list[str]:
    """The sentences of ``text`` that state a share of a sweep's points, a flip point or a threshold."""
    flat = re.sub(r"\s+", " ", text)
    return [m.group(0) for p in THRESHOLD_PATTERNS for m in re.finditer(p, flat, re.I)]


def test_no_hand_written_text_states_where_a_claim_flips() -> None:
    """Where a claim flips and how often it holds are findings of a sweep: only docs/findings.md, generated from
    the stored results, states them; the README, the other docs and the notebooks' prose do not.  The check
    objects to a planted sentence of each kind."""
    found = {name: threshold_sentences(text) for name, text in _hand_written_prose().items()}
    assert {k: v for k, v in found.items() if v} == {}
    for planted in (
        "sim.chattering holds at 38 % of the points",
        "it is confirmed at 11% of the design",
        "the claim flips at asc.beta0 = 0.67 N m",
        "the bounds hold where hardware.rotor_inertia exceeds about 9e-6 kg m^2",
        "the error bounds hold where the rotor inertia exceeds about 9e-6 kg m^2",
    ):
        assert threshold_sentences(f"Some prose. {planted}. More prose.") != [], planted


def test_the_committed_findings_render_from_their_committed_data() -> None:
    """Two computations that must agree: docs/findings.md as committed, and findings.md rendered again from the
    committed docs/findings.json (the data `report --findings` writes beside it), character for character; so each
    share and flip point the committed prose states is one the stored results give."""
    from assc_verify.report.findings import render_findings

    docs = Path(__file__).resolve().parents[1] / "docs"
    data = json.loads((docs / "findings.json").read_text())
    assert render_findings(data) == (docs / "findings.md").read_text()
    flips = [f for c in data["claims"] for f in (c.get("robustness") or {}).get("flip_points") or []]
    assert flips and all({"assumption", "value", "inside_range", "direction", "provenance"} <= set(f) for f in flips)


def test_the_committed_findings_have_todays_verdicts(report) -> None:
    from pathlib import Path

    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    findings = (Path(__file__).resolve().parents[1] / "docs" / "findings.md").read_text()
    committed = dict(re.findall(r"^- \*\*([\w.-]+)\*\* \(.*?\): \*\*([a-z ]+)\*\*\.", findings, re.M))
    now = {c["id"]: c["verdict"] for c in d["claims"]}
    # the module's report has no sampled-data study and no long horizon; the committed one has both
    unjudged = {k: committed.get(k) for k in ("stab.sampled", "stab.uub_practice")}
    assert committed == {**now, **unjudged} and None not in unjudged.values()


def test_the_claims_table_says_what_the_sweep_found(report) -> None:
    summary, _ = report
    md = summary.report_md.read_text()
    d = json.loads(summary.results_json.read_text())
    assert "| id | claim | where | verdict | evidence | figure | robustness |" in md
    rows = {line.split(" | ")[0].strip("| "): line for line in md.splitlines() if line.startswith("| ")}
    swept = {c["id"]: c for c in d["robustness"]["claims"]}
    assert set(swept) == {c["id"] for c in d["claims"] if c["id"].startswith("model.")}
    for c in d["claims"]:
        if c["id"] in swept:
            assert rows[c["id"]].rstrip(" |").endswith(swept[c["id"]]["summary"])
        else:
            assert rows[c["id"]].rstrip(" |").endswith("not swept")
    robust = sum(c["robust"] for c in swept.values())
    assert f"{len(swept)} of {len(d['claims'])} claims swept, {robust} robust" in md
    assert d["robustness"]["design"]["samples"] == 4


def test_a_folder_without_a_sweep_is_refused_before_anything_is_written(tmp_path) -> None:
    from assc_verify.errors import OptionError

    with pytest.raises(OptionError, match="robustness"):
        write_report(tmp_path / "r", ReportOptions(robustness=tmp_path))
    assert not (tmp_path / "r").exists()


def test_files_are_written(report) -> None:
    summary, lines = report
    assert summary.report_md.is_file() and summary.results_json.is_file()
    assert summary.figures and all(f.is_file() and f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in summary.figures)
    assert any("section 'model'" in line for line in lines)  # progress output
    assert any(re.match(r"\[\s*\d+\.\d s\]   section 'model' took \d+\.\d s", line) for line in lines)


def test_results_json_times_each_section_and_step(report) -> None:
    summary, _ = report
    t = json.loads(summary.results_json.read_text())["timings"]
    from assc_verify.report.sections import SECTIONS

    assert set(t["sections_s"]) == set(SECTIONS) and all(v > 0 for v in t["sections_s"].values())
    assert t["steps"] and {s["section"] for s in t["steps"]} <= set(SECTIONS)
    for key, total in t["sections_s"].items():  # a section's steps lie within it
        assert sum(s["seconds"] for s in t["steps"] if s["section"] == key) <= total + 1e-6
    # sections run side by side on the report's workers: their times add up to at most workers x the wall time
    assert t["workers"] >= 1 and sum(t["sections_s"].values()) <= t["workers"] * t["total_s"]
    assert set(t["jobs_s"]) >= set(SECTIONS) and t["pool"]
    assert {"disk_hits", "compiled", "memory_hits", "seconds", "simulations_run", "simulations_reused"} <= set(
        t["cache"]
    )
    assert t["cache"]["simulations_reused"] >= 2  # seed 0 of the batch, the step study's base run
    # CPU time, read by the job's own process at each event: every job has one, and its steps' lie within it
    assert set(t["jobs_cpu_s"]) == set(t["jobs_s"]) and all(v > 0 for v in t["jobs_cpu_s"].values())
    for key, cpu in t["jobs_cpu_s"].items():
        assert sum(s.get("cpu_s", 0.0) for s in t["steps"] if s["section"] == key) <= cpu + 1e-6
    assert all("cpu_s" in s for s in t["steps"])


def test_results_json_claims_and_parameters(report) -> None:
    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    assert d["claims"], "no claims"
    for c in d["claims"]:
        assert set(c) >= {"id", "quote", "where", "verdict", "evidence"}
        assert c["verdict"] in VERDICTS and c["evidence"]
    ids = {c["id"] for c in d["claims"]}
    assert {"model.eq18_rigid_body", "model.property1_M", "model.property2"} <= ids
    assert {"trajectory.eq19_time", "trajectory.ik"} <= ids
    assert {"params.rigid_body", "params.solid_links"} <= ids
    assert {"sim.weights_converge", "sim.approx_1e-5", "sim.assc_tracks_better", "sim.chattering"} <= ids
    assert set(d["sections"]["simulation"]["runs"]) == {"assc", "asc", "ctc", "pdg", "smc"}
    assert {"stab.eq4", "stab.eq10", "stab.eq14", "stab.eq15", "stab.uub_proof", "stab.uub_fuzzy"} <= ids
    assert d["sections"]["trajectory"]["summary"]["within_limits"] is True
    assert all(p["provenance"] in PROVENANCES and p["unit"] for p in d["parameters"])
    assert {a["name"] for a in d["assumed"]} >= {"g", "velocity", "lc2"}
    assert d["sections"]["model"]["crosscheck"]["agree"] is True
    # Property 1's found values (grid and IPOPT) inside their certified brackets (branch and bound on intervals)
    found, cert = d["sections"]["model"]["crosscheck"]["property1"], d["sections"]["model"]["property1_certified"]
    assert cert["m_min"]["bound"] <= found["m_min"] and found["m_max"] <= cert["m_max"]["bound"]
    assert found["b_G"] <= cert["b_G"]["bound"] and cert["m_min"]["bound"] > 0


def test_markdown_has_the_claims_table_and_every_claim(report) -> None:
    summary, _ = report
    md = summary.report_md.read_text()
    d = json.loads(summary.results_json.read_text())
    assert "| id | claim | where | verdict | evidence | figure | robustness |" in md
    for c in d["claims"]:
        assert c["id"] in md
    for f in summary.figures:
        assert f"]({f.name})" in md
    assert "## Assumed values" in md and "`g` = 9.81" in md


def test_verdicts_follow_the_cross_check(urdf_text: str, write_urdf) -> None:
    """A URDF that disagrees turns the eq. (18) claim to refuted; the paper's turns it to confirmed."""
    good = crosscheck(load_scorbot(), Eq18Model(), samples=100)
    heavier = load_scorbot(write_urdf(urdf_text.replace('iyy="0.005778"', 'iyy="0.0059"')))
    bad = crosscheck(heavier, Eq18Model(), samples=100)
    verdict = lambda cc: {c.id: c.verdict for c in model_claims(cc)}  # noqa: E731
    assert verdict(good)["model.eq18_rigid_body"] == CONFIRMED
    assert verdict(bad)["model.eq18_rigid_body"] == REFUTED


def test_coriolis_bound_verdict_comes_from_c_C() -> None:
    """Property 1's constant b_C is refuted because c_C > 0; a model with C = 0 would confirm it."""
    cc = crosscheck(load_scorbot(), Eq18Model(), samples=50)
    assert {c.id: c.verdict for c in model_claims(cc)}["model.property1_C"] == REFUTED
    p1 = cc.property1
    zero = dataclasses.replace(
        p1, c_C=dataclasses.replace(p1.c_C, value=0.0), b_C=dataclasses.replace(p1.b_C, value=0.0)
    )
    cc0 = dataclasses.replace(cc, property1=zero)
    assert {c.id: c.verdict for c in model_claims(cc0)}["model.property1_C"] == CONFIRMED


def test_trajectory_verdict_follows_the_ik() -> None:
    """The IK row is confirmed only if the path stays inside the limits with a tiny FK residual."""
    from assc_verify.claims import trajectory
    from assc_verify.kinematics import IKOptions
    from assc_verify.trajectory import sample_trajectory

    good = sample_trajectory(duration=50.0, rate=5.0, robot=scorbot())
    bad = sample_trajectory(
        duration=50.0, rate=5.0, elbow="down", options=IKOptions(enforce_limits=False), robot=scorbot()
    )
    verdict = lambda tr: trajectory.PART.judge_all(trajectory.from_trajectory(tr))["trajectory.ik"].verdict  # noqa: E731
    assert verdict(good) == CONFIRMED and verdict(bad) == REFUTED


def test_property2_verdict_follows_the_skew_check() -> None:
    cc = crosscheck(load_scorbot(), Eq18Model(PaperParameters()), samples=50)
    broken = dataclasses.replace(cc, skew_paper=dataclasses.replace(cc.skew_paper, holds=False))
    assert {c.id: c.verdict for c in model_claims(broken)}["model.property2"] == REFUTED


def test_a_certified_bound_is_printed_rounded_outward() -> None:
    """The printed digits of a bound are still a bound: 0.0024782976 as a lower bound is 0.0024782 (not
    0.0024783), as an upper bound 0.0024783."""
    from assc_verify.report.common import bound_text as fmt_bound

    rng = np.random.default_rng(0)
    for x in rng.normal(size=2000) * 10.0 ** rng.uniform(-6, 6, size=2000):
        assert float(fmt_bound(float(x), 5, up=True)) >= x and float(fmt_bound(float(x), 5, up=False)) <= x
    assert fmt_bound(0.0024782976042160773, 5, up=False) == "0.0024782"
    assert fmt_bound(0.0024782976042160773, 5, up=True) == "0.0024783"


def test_the_evidence_says_which_numbers_are_certified_and_which_searched(report) -> None:
    """model.property1_M and _G state their certified bounds (and the method, gap and boxes), which are the
    results' own brackets printed outward; property1_C gives its certified c_C and says b_C is searched.
    stab.beta, uub_proof, uub_fuzzy and uub_certified state the certified eps_m, beta condition, corrected bounds
    and counterexample box as the results have them (printed outward); the equations, the sampled-data limit
    and the long horizon say theirs are searched."""
    from assc_verify.claims.core import SEARCHED
    from assc_verify.report.common import bound_text

    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    ev = {c["id"]: c["evidence"] for c in d["claims"]}
    cert = d["sections"]["model"]["property1_certified"]
    assert f"lambda_min(M) >= {bound_text(cert['m_min']['bound'], 5, up=False)}" in ev["model.property1_M"]
    assert f"lambda_max(M) <= {bound_text(cert['m_max']['bound'], 5, up=True)}" in ev["model.property1_M"]
    assert f"||G|| <= {bound_text(cert['b_G']['bound'], 5, up=True)} N m" in ev["model.property1_G"]
    assert "branch and bound on interval enclosures, gap" in ev["model.property1_G"]
    assert f"c_C <= {bound_text(cert['c_C']['bound'], 5, up=True)} kg m^2" in ev["model.property1_C"]
    # c_C's two searches: the bracket keeps the sphere's found value and the smaller of the two bounds, which the
    # model section prints outward
    sphere, unfolded = cert["c_C_sphere"], cert["c_C_unfolded"]
    assert cert["c_C"]["found"] == sphere["found"] and cert["c_C"]["bound"] == min(sphere["bound"], unfolded["bound"])
    md = summary.report_md.read_text()
    assert f"certified <= {bound_text(unfolded['bound'], 5, up=True)} in {unfolded['boxes']} boxes" in md
    assert "b_C is searched, not certified" in ev["model.property1_C"]
    u = d["sections"]["stability"]["certified"]
    eps = f"eps_m certified in [{u['eps_m']['found']:.5g}, {bound_text(u['eps_m']['bound'], 5, up=True)}] N m"
    assert f"gap {u['eps_m']['gap']:.1%}, {u['eps_m']['boxes']} boxes" in ev["stab.beta"]
    assert all(eps in ev[k] for k in ("stab.beta", "stab.uub_proof", "stab.uub_certified"))
    assert f"beta >= {bound_text(u['beta_condition'], 5, up=True)} N m" in ev["stab.uub_proof"]
    assert f"||s|| > {bound_text(u['eta1_proof'], 5, up=True)}" in ev["stab.uub_proof"]
    assert f"||s|| > {bound_text(u['eta1_fuzzy'], 5, up=True)} for the fuzzy gain" in ev["stab.uub_certified"]
    assert f"dL/dt >= {bound_text(u['box']['dLdt'][0], 3, up=False)} > 0" in ev["stab.uub_fuzzy"]
    certified = {"stab.beta", "stab.uub_proof", "stab.uub_fuzzy", "stab.uub_certified"}
    assert all("Certified:" in ev[k] and SEARCHED not in ev[k] for k in certified)
    searched = [k for k in ev if k.startswith("stab.") and k not in certified]
    assert searched and all(ev[k].endswith(SEARCHED) for k in searched)


FILE_SUFFIXES = (".png", ".svg", ".c", ".h", ".md", ".json", ".elf", ".bin", ".csv")


def _strings(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from _strings(v)
    elif isinstance(x, list):
        for v in x:
            yield from _strings(v)
    elif isinstance(x, str):
        yield x


def test_every_file_results_json_names_is_in_the_finished_report(report) -> None:
    """results.json names each file the report wrote (figures, the generated C) by its name in the finished
    report, relative to it: each such name exists there, and no name points into the staging folder the report
    was built in (gone once it is moved into place)."""
    summary, _ = report
    text = summary.results_json.read_text()
    assert ".partial-" not in text and ".partial-" not in summary.report_md.read_text()
    named = [s for s in _strings(json.loads(text)) if s.endswith(FILE_SUFFIXES) and "\n" not in s and " " not in s]
    generated = [s for s in named if "/" in s or (summary.out_dir / s).exists()]
    assert any(s.endswith(".c") for s in generated), "the embedded section names its generated C"
    missing = [s for s in generated if Path(s).is_absolute() or not (summary.out_dir / s).exists()]
    assert missing == []


def test_paths_inside_a_staging_folder_are_rewritten_relative_to_it(tmp_path) -> None:
    """relative_to_folder: an absolute path and a relative one through '..' into the folder become its own
    relative names; a path outside and a plain string stay as they were."""
    from assc_verify.files import relative_to_folder

    stage = tmp_path / ".report.partial-abc"
    (stage / "embedded").mkdir(parents=True)
    inside = str(stage / "embedded" / "f.c")
    dotted = str(tmp_path / "report" / ".." / ".report.partial-abc" / "embedded" / "f.c")
    outside = str(tmp_path / "other" / "g.c")
    got = relative_to_folder({"a": [inside, dotted], "b": outside, "c": "text", "d": 3}, stage)
    assert got == {"a": ["embedded/f.c", "embedded/f.c"], "b": outside, "c": "text", "d": 3}


class _Page:
    """index.html read by the standard library's HTML parser: every tag with its attributes, in order."""

    def __init__(self, text: str) -> None:
        from html.parser import HTMLParser

        self.tags: list[tuple[str, dict[str, str | None]]] = []
        page = self

        class P(HTMLParser):
            def handle_starttag(self, tag, attrs):  # type: ignore[no-untyped-def]
                page.tags.append((tag, dict(attrs)))

        P().feed(text)

    def all(self, tag: str, **match: str) -> list[dict[str, str | None]]:
        return [a for t, a in self.tags if t == tag and all(a.get(k) == v for k, v in match.items())]


def test_the_web_page_holds_every_claim_and_every_figure_inline(report) -> None:
    """index.html against results.json (two renderings of one report): one row per claim with its id, verdict,
    part and robustness label; each row's evidence row holds the claim's evidence sentence and its figure, the
    same bytes as the PNG beside the report; every image is inline (no file, no network: the page opens from the
    disk); the filters offer every verdict and every part; the header states the version, cores and claims."""
    import base64

    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    assert summary.index_html is not None and summary.index_html.name == "index.html"
    text = summary.index_html.read_text(encoding="utf-8")
    page = _Page(text)
    rows = page.all("tr", **{"class": "claim"})
    assert [r["data-id"] for r in rows] == [c["id"] for c in d["claims"]]
    swept = {c["id"]: c for c in d["robustness"]["claims"]}
    for row, c in zip(rows, d["claims"], strict=True):
        assert row["data-verdict"] == c["verdict"] and row["data-part"] == c["id"].split(".")[0]
        want = ("robust" if swept[c["id"]]["robust"] else "fragile") if c["id"] in swept else "not swept"
        assert row["data-robust"] == want
    import html as html_mod

    plain = html_mod.unescape(text)  # the page's text as a reader sees it
    for c in d["claims"]:
        assert c["evidence"] in plain
    images = page.all("img")
    assert images and all(str(i["src"]).startswith("data:image/png;base64,") for i in images)
    figures = {str(a["data-name"]): a for a in page.all("figure") if a.get("data-name")}
    drawn = [f for s in d["sections"].values() for f in s["figures"]]
    assert sorted(figures) == sorted(drawn)  # each figure once
    vector = 0
    for name in drawn:
        svg = (summary.out_dir / name).with_suffix(".svg")
        if svg.is_file():  # a line plot: its SVG inline, the same markup once its ids' prefix is taken off
            vector += 1
            prefix = f"{figures[name]['id']}-"
            start = text.index("<svg", text.index(f'<figure id="{figures[name]["id"]}"'))
            inline = text[start : text.index("</svg>", start) + 6]
            own = svg.read_text(encoding="utf-8")
            assert inline.replace(prefix, "") == own[own.index("<svg") :].rstrip()
        else:  # a raster: the PNG's own bytes
            png = next(i for i in images if i.get("alt") == name)
            assert base64.b64decode(str(png["src"]).split(",", 1)[1]) == (summary.out_dir / name).read_bytes()
    rasters = {n for n in drawn if not (summary.out_dir / n).with_suffix(".svg").is_file()}
    assert rasters == {"model_eigen_landscape.png"} and vector == len(drawn) - 1  # the line plots are vectors
    slots = {str(a["data-fig"]) for a in page.all("div", **{"class": "fig-slot"})}
    for c in d["claims"]:  # a row with a figure opens the section's copy of it
        if c["figure"]:
            assert figures[c["figure"]]["id"] in slots, c["figure"]
    for t, a in page.tags:  # nothing fetched from anywhere
        for attr in ("src", "href"):
            assert not str(a.get(attr) or "").startswith(("http:", "https:", "//")), (t, a)
    assert all(f"<option>{v}</option>" in text for v in VERDICTS)  # the verdict filter offers every verdict
    options = {a.get("value") for a in page.all("option")}
    assert {c["id"].split(".")[0] for c in d["claims"]} <= options  # and the part filter every part
    assert f"assc-verify {d['generator']['version']}" in text and f"{len(d['claims'])} claims:" in text


def test_the_web_pages_figures_say_their_values_on_hover_as_results_json_has_them(report) -> None:
    """The hover texts of the certified paving, the decrease regions and the experiment's (period, K) map against
    results.json (two records of one run): one text per t box of the paving with its certified bound, one per
    searched counterexample with its ||s||, ||W~||_F and dL/dt, one for the certified box with its dL/dt
    bracket, and one per cell of the map with its spectral radius and whether it meets the paper's bounds."""
    import xml.etree.ElementTree as ET

    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    ns = "{http://www.w3.org/2000/svg}"

    def tips(name: str) -> dict[str, str]:
        root = ET.parse((summary.out_dir / name).with_suffix(".svg")).getroot()
        return {str(g.get("id")): str(g.find(f"{ns}title").text) for g in root.iter(f"{ns}g")
                if g.find(f"{ns}title") is not None}  # fmt: skip

    st = d["sections"]["stability"]
    found = {k: ce for k, ce in st["counterexamples"].items() if ce is not None}
    for name in ("stability_regions.png", "stability_certified.png"):
        t = tips(name)
        for key, ce in found.items():
            for part in (f"||s|| = {ce['s_norm']:.4g}", f"||W~||_F = {ce['Wt_norm']:.4g}", f"dL/dt = {ce['dLdt']:.4g}"):
                assert part in t[f"ce-{key}"], (name, key, part)
    t = tips("stability_certified.png")
    pav = st["certified"]["paving"]
    assert len([k for k in t if k.startswith("paving-")]) == len(pav)
    for k, (t0, t1, b) in enumerate(pav):
        assert f"t in [{t0:.4g}, {t1:.4g}] s: certified ||psi - W^T h|| <= {b:.5g} N m" in t[f"paving-{k}"]
    box = st["certified"]["box"]
    if box is not None:
        assert f"dL/dt in [{box['dLdt'][0]:.4g}, {box['dLdt'][1]:.4g}]" in t["box"]
    m = d["sections"]["experiment"]["map"]
    t = tips("exp_stability_map.png")
    cells = [(i, j) for i in range(len(m["gains"])) for j in range(len(m["periods_s"]))]
    assert len(t) == len(cells)
    for k, (i, j) in enumerate(cells):
        text = t[f"cell-{k}"]
        assert f"K = {m['gains'][i]:g} N m s/rad: spectral radius {m['radius'][i][j]:.4g}" in text
        assert f"period {m['periods_s'][j] * 1e3:g} ms" in text
        assert text.endswith("yes" if m["meets_bounds"][i][j] else "no")


def test_the_web_page_of_a_report_without_figures_on_disk_leaves_them_out(tmp_path) -> None:
    """page_data on a results.json whose figures are not in the folder: no image, no error; an unknown part of
    your own is labelled as yours; a margin of None sorts last (empty data-margin), an infinite one (written
    "-inf" by results.json) is shown as it is and sorts as -Infinity; a swept claim's flip points are in its row
    in the sweep's own words (robustness.flips.flip_text)."""
    from assc_verify.report.html import page_data, write_html
    from assc_verify.robustness.flips import flip_text

    flip = {"assumption": "gains.F", "value": 3.2, "inside_range": True, "direction": "down", "verdict": "confirmed",
            "default": 10.0, "unit": "1", "provenance": "assumed"}  # fmt: skip
    results = {
        "paper": {"title": "T", "authors": "A", "venue": "V"},
        "robot": {"name": "r", "joints": 2, "dynamics": "d", "digest": "x"},
        "generator": {"version": "0", "generated_utc": "now", "python": "3", "platform": "p"},
        "options": {"seed": 0},
        "summary": {"confirmed": 1, "refuted": 0, "not checkable": 0},
        "claims": [{"id": "toy.a", "quote": "q", "where": "w", "verdict": "confirmed", "evidence": "e",
                    "figure": "missing.png", "margin": None},
                   {"id": "toy.b", "quote": "q", "where": "w", "verdict": "refuted", "evidence": "e",
                    "figure": None, "margin": "-inf"}],
        "sections": {"toy": {"title": "Toy", "figures": ["missing.png"]}},
        "assumed": [], "parameters": [], "wall_time_s": 1.0,
        "robustness": {"claims": [{"id": "toy.b", "robust": False, "summary": "fragile over 4 points",
                                   "flip_points": [flip]}]},
    }  # fmt: skip
    data = page_data(results, tmp_path, "cmd")
    assert data["claims"][0]["figure_id"] is None and data["claims"][0]["part_label"] == "toy (your own)"
    text = write_html(tmp_path, results, "cmd").read_text()
    assert "<img" not in text and "<svg" not in text and 'data-margin=""' in text
    assert 'data-margin="-Infinity"' in text and "<td>-inf</td>" in text  # results.json's "-inf", sorted first
    import html as html_mod

    plain = html_mod.unescape(text)  # the swept claim's flip point, in words, in its row; its label
    assert flip_text(flip) + " (inside the plausible range)" in plain and 'data-robust="fragile"' in text
    assert data["claims"][0]["robustness"]["label"] == "not swept"


def _section_of(cid: str) -> str:
    """The report's section that measures claim ``cid`` (its id's prefix, as the web page maps it)."""
    from assc_verify.report.html import PARTS

    part = cid.split(".", 1)[0]
    return PARTS[part][1] if part in PARTS else part


def _browser():  # type: ignore[no-untyped-def]
    """Headless Chromium driven by Selenium (Debian's chromium and chromium-driver; scripts/browser-check --install
    installs them), or None where either is missing."""
    import shutil

    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        return None
    binary, driver = shutil.which("chromium") or shutil.which("chromium-browser"), shutil.which("chromedriver")
    if binary is None or driver is None:
        return None
    opts = webdriver.ChromeOptions()
    opts.binary_location = binary
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=opts)


def test_the_web_page_works_in_a_real_browser(report) -> None:
    """index.html opened from the disk in headless Chromium, checked from the page as rendered against
    results.json: no console error; every figure loaded (natural width > 0); one row per claim; sorting by
    verdict orders the rows; filtering by "refuted" shows exactly the refuted claims; a click on a row opens its
    evidence, with the claim's evidence sentence in it and a copy of its figure; every inline SVG figure is drawn
    (width > 0); the page fetched nothing but from the disk; the pointer over a box of the certified paving hovers
    that box, whose hover text is the box's
    certified bound as results.json has it."""
    driver = _browser()
    if driver is None:
        pytest.skip("no headless Chromium here (scripts/browser-check --install installs it)")
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    try:
        driver.get(summary.index_html.resolve().as_uri())
        severe = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
        assert severe == [], severe
        widths = driver.execute_script("return Array.from(document.images).map(i => i.complete ? i.naturalWidth : 0)")
        assert widths and min(widths) > 0
        fetched = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
        assert [u for u in fetched if not u.startswith(("file:", "data:"))] == []  # no request to the network
        drawn = driver.execute_script(
            "return Array.from(document.querySelectorAll('figure[data-name] > svg'))"
            ".map(s => s.getBoundingClientRect().width)"
        )
        assert len(drawn) >= 20 and min(drawn) > 0
        pav = d["sections"]["stability"]["certified"]["paving"]
        k = len(pav) // 2
        box = driver.find_element(By.ID, f"fig-stability_certified_png-paving-{k}")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", box)
        ActionChains(driver).move_to_element(box).perform()
        assert driver.execute_script("return arguments[0].matches(':hover')", box)
        tip = driver.execute_script("return arguments[0].querySelector('title').textContent", box)
        assert f"<= {pav[k][2]:.5g} N m" in tip
        rows = driver.find_elements(By.CSS_SELECTOR, "#claims-table tr.claim")
        assert len(rows) == len(d["claims"])
        driver.find_element(By.CSS_SELECTOR, "#claims-table th[data-key='verdict']").click()
        order = driver.execute_script(
            "return Array.from(document.querySelectorAll('#claims-table tr.claim')).map(r => r.dataset.verdict)"
        )
        assert order == sorted(order) and sorted(order) == sorted(c["verdict"] for c in d["claims"])
        Select(driver.find_element(By.ID, "f-verdict")).select_by_visible_text("refuted")
        shown = driver.execute_script(
            "return Array.from(document.querySelectorAll('#claims-table tr.claim')).filter(r => !r.hidden)"
            ".map(r => r.dataset.id)"
        )
        assert sorted(shown) == sorted(c["id"] for c in d["claims"] if c["verdict"] == "refuted")
        first = next(c for c in d["claims"] if c["verdict"] == "refuted")
        driver.find_element(By.ID, f"row-{first['id']}").click()
        details = driver.find_element(By.ID, f"details-{first['id']}")
        assert details.is_displayed() and first["evidence"][:60] in details.text
        from assc_verify.report.common import part_commands

        own = part_commands(None, samples=d["options"]["samples"], seed=d["options"]["seed"]).get(
            _section_of(first["id"]), []
        )
        assert "assc-verify report" in details.text and all(c in details.text for c in own)  # its commands
        with_figure = next(c for c in d["claims"] if c["figure"])
        Select(driver.find_element(By.ID, "f-verdict")).select_by_visible_text("all")
        driver.find_element(By.ID, f"row-{with_figure['id']}").click()
        copies = driver.execute_script(
            "return Array.from(document.getElementById(arguments[0]).querySelectorAll('.fig-slot figure'))"
            ".map(f => [f.dataset.name, f.getBoundingClientRect().width])",
            f"details-{with_figure['id']}",
        )
        assert copies and copies[0][0] == with_figure["figure"] and copies[0][1] > 0
    finally:
        driver.quit()


@pytest.mark.parametrize("robot", [None, "ur5"])
def test_every_recompute_command_is_one_the_command_line_takes(robot) -> None:
    """The one table of recomputing commands (report.common.part_commands) read by the command line's own parser:
    each command parses, for the paper's robot and for another; a command with an option the parser does not
    have is refused (the check can fail); each section of the report has its commands, and the paper's parameter
    table only on the paper's robot."""
    import shlex

    from assc_verify.cli.parser import build_parser
    from assc_verify.report.common import part_commands
    from assc_verify.report.sections import SECTIONS

    parser = build_parser()
    table = part_commands(robot, samples=200, seed=3, duration=5.0)
    assert set(table) == set(SECTIONS) - ({"parameters"} if robot else set())
    for commands in table.values():
        for c in commands:
            words = shlex.split(c)
            assert words[0] == "assc-verify"
            parser.parse_args(words[1:])
    with pytest.raises(SystemExit):
        parser.parse_args(shlex.split(table["model"][0])[1:] + ["--no-such-option"])


def test_reproduce_and_the_web_pages_rows_give_the_same_commands(report) -> None:
    """report.md's Reproduce section and each row of index.html against the one table (two renderings of it):
    every command of a section the report ran is in Reproduce, and a claim's row lists its section's."""
    import html as html_mod

    from assc_verify.report.common import part_commands

    summary, _ = report
    d = json.loads(summary.results_json.read_text())
    opts = d["options"]
    table = part_commands(None, samples=opts["samples"], seed=opts["seed"])
    md = summary.report_md.read_text()
    reproduce = md[md.index("## Reproduce") :]
    page = html_mod.unescape(summary.index_html.read_text(encoding="utf-8"))
    for commands in table.values():
        for c in commands:
            assert c in reproduce, c
    for c in d["claims"]:
        section = _section_of(c["id"])
        details = page[page.index(f'id="details-{c["id"]}"') :]
        details = details[: details.index("</tr>")]
        for cmd in table.get(section, []):
            assert cmd in details, (c["id"], cmd)


def test_an_unchanged_report_is_reused_whole_and_says_so(report_run, tmp_path: Path) -> None:
    """The small report of this module written again with the same options and store (two runs of one
    report): every job reused, none computed; results.json equal to the first key by key but for the timings,
    the wall time and the date; every figure the same bytes; the progress says how many were reused."""
    summary, _, opts = report_run
    lines: list[str] = []
    again = write_report(tmp_path / "again", opts, lines.append)
    first, second = (json.loads(s.results_json.read_text()) for s in (summary, again))
    for d in (first, second):
        for key in ("timings", "wall_time_s"):
            d.pop(key)
        d["generator"].pop("generated_utc")
    assert first == second
    for f in summary.figures:
        assert (again.out_dir / f.name).read_bytes() == f.read_bytes(), f.name
    said = next(line for line in lines if "stored results:" in line)
    jobs = said.split("stored results: ")[1].split(" of ")[1].split(" jobs")[0]
    assert f"stored results: {jobs} of {jobs} jobs reused, 0 computed and stored" in said, said


def test_the_options_know_the_sections_the_report_renders() -> None:
    """SECTION_KEYS (what ReportOptions checks ``skip`` against) and the rendered SECTIONS, in one order; a skip
    that names no section is refused by name."""
    from assc_verify.errors import OptionError
    from assc_verify.report.common import SECTION_KEYS
    from assc_verify.report.sections import SECTIONS

    assert tuple(SECTIONS) == SECTION_KEYS
    with pytest.raises(OptionError, match="nonsense"):
        ReportOptions(skip=("nonsense",))


@pytest.mark.parametrize(
    "svg",
    ['<svg xmlns="http://www.w3.org/2000/svg"><script>alert(1)</script></svg>',
     '<svg xmlns="http://www.w3.org/2000/svg"><rect onmouseover="alert(1)"/></svg>',
     "not an svg at all", b"\xff\xfe not text"],
    ids=["a script", "an event handler", "not an SVG", "not UTF-8"],
)  # fmt: skip
def test_an_svg_that_holds_something_active_is_shown_as_its_png(tmp_path, svg) -> None:
    """A figure's SVG with a script or an event handler (a sweep folder is the user's, and its files are copied
    into the report), or one that is not an SVG, is not put inline: the page shows the PNG beside it."""
    from assc_verify.report.html import _figure, inline_svg

    (tmp_path / "f.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (tmp_path / "f.svg").write_bytes(svg.encode() if isinstance(svg, str) else svg)
    f = _figure(tmp_path, "f.png")
    assert f["svg"] is None and str(f["uri"]).startswith("data:image/png;base64,")
    (tmp_path / "g.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"><g id="a"><title>on top</title></g></svg>')
    assert (
        inline_svg(tmp_path / "g.svg", "p-")
        == '<svg xmlns="http://www.w3.org/2000/svg"><g id="p-a"><title>on top</title></g></svg>'
    )
