"""The verification report as one document: ``report.md``, ``results.json`` and the figures in one folder.

The report is assembled from its sections (:data:`~assc_verify.report.sections.SECTIONS`, one module per
part of the paper), run as jobs (:mod:`~assc_verify.report.jobs`) in parallel; the claims of all sections
make the claims table at the top, the parameter bundles' registry the parameter table at the end.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import json
import platform
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from assc_verify._check import require_type
from assc_verify.claims.core import VERDICTS, Claim
from assc_verify.errors import OptionError
from assc_verify.files import relative_to_folder, staged_dir, to_jsonable
from assc_verify.params import assumed_rows, parameter_rows
from assc_verify.plugins import resolve_with_task
from assc_verify.report import sections
from assc_verify.report.common import (
    PAPER,
    Progress,
    ReportOptions,
    ReportSummary,
    fmt_g,
    markdown_table,
    part_commands,
    value_cell,
)
from assc_verify.report.jobs import finish
from assc_verify.robot import Robot
from assc_verify.robots.scorbot.robot import scorbot


# ----------------------------------------------------------------------------- assembly
def parameter_table() -> list[dict[str, Any]]:
    """Every parameter the report uses, with its group, value, unit, provenance and source (results.json's
    ``parameters``)."""
    from assc_verify.claims.assumptions import bundles
    from assc_verify.experiment.hardware import DigitalLoop, ExperimentSetup

    rows = []
    for b in bundles(table=True):
        rows += parameter_rows(b.cls(), b.title)
    lp, setup = DigitalLoop(), ExperimentSetup()
    for name, value, doc in (
        ("torque_map", lp.torque_map, "torque to voltage: 'model' inverts the motor model, 'linear' is proportional"),
        ("velocity_filter", "none", "the velocity is the raw difference of two encoder readings over the period"),
        ("delay", "none", "each command is applied at once, not one period late"),
        ("warm_start", setup.warm_start, "initial weights: the last weights of the paper's simulation, not zero"),
    ):
        rows.append(
            {
                "group": "experiment digital loop",
                "name": name,
                "value": value,
                "unit": "(choice)",
                "provenance": "assumed",
                "source": "docs/assumptions.md#experiment-hardware",
                "description": doc,
                "plausible_low": None,
                "plausible_high": None,
                "plausible_scale": None,
                "plausible_reason": "a choice, not a number: each alternative is an option of assc-verify experiment",
                "swept": False,
            }
        )
    rows.append(
        {
            "group": "gains assc",
            "name": "fuzzy membership functions",
            "value": 7.0,
            "unit": "triangles",
            "provenance": "assumed",
            "source": "Figs. 2-3 shown only as pictures; docs/assumptions.md#fuzzy-gain",
            "description": "7 uniform triangles on [0, 1], peaks k/6, half-width 1/6, input and output",
            "plausible_low": None,
            "plausible_high": None,
            "plausible_scale": None,
            "plausible_reason": "a shape, not a number: compiled into the closed loop, so not swept",
            "swept": False,
        }
    )
    return rows


def _robustness_summary(sweep: dict[str, Any] | None, claims: list[Claim]) -> str:
    if sweep is None:
        return (
            "Robustness: not swept. Whether each verdict survives the assumed values' plausible ranges is "
            f"measured by `{ROBUSTNESS_COMMAND}` (about 10 minutes on 2 cores)."
        )
    ids = {c.id for c in claims}
    swept = [c for c in sweep["claims"] if c.get("id") in ids]
    robust = sum(bool(c.get("robust")) for c in swept)
    d = sweep["design"]
    fragile = [c["id"] for c in swept if not c.get("robust")]
    return (
        f"Robustness ({d['method']} design, {d['samples']} points, seed {d['seed']}, {len(d['assumptions'])} "
        f"assumptions): {len(swept)} of {len(claims)} claims swept, {robust} robust, {len(swept) - robust} fragile"
        + (f" ({', '.join(fragile)})" if fragile else "")
        + "."
    )


def write_report(
    out: str | Path = "report",
    options: ReportOptions | None = None,
    progress: Progress | None = None,
) -> ReportSummary:
    """Run every section and write ``report.md``, ``results.json`` and the figures.

    Args:
        out: output folder (created if missing).
        options: what to compute (default :class:`ReportOptions`).
        progress: called with one line per step (default: silent).

    Returns:
        :class:`ReportSummary`.
    """
    opts = ReportOptions() if options is None else options
    require_type("options", opts, ReportOptions)
    # a bad URDF or robot name, or a robot without a task to follow, is refused before anything is written
    robot = scorbot(opts.urdf) if opts.robot is None else resolve_with_task(opts.robot)
    if opts.robot is not None:  # and so is one with a joint that moves no mass (no gain keeps its loop stable)
        from assc_verify.claims.assumptions import Inputs
        from assc_verify.claims.simulation import gain_scale

        gain_scale(robot, Inputs().gains("assc").K, Inputs().scenario().step)
    read_robustness(opts.robustness)  # and so is a folder without a sweep
    say = progress or (lambda _msg: None)
    final_dir = Path(out) if isinstance(out, (str, Path)) and str(out) else None
    if final_dir is None:
        raise OptionError("out", out, "must be a folder path")
    with staged_dir(final_dir) as stage, _plugin_parts(robot):
        summary = _write_report(stage, final_dir, opts, say, robot)
    return dataclasses.replace(
        summary,
        out_dir=final_dir,
        report_md=final_dir / summary.report_md.name,
        results_json=final_dir / summary.results_json.name,
        findings_md=final_dir / summary.findings_md.name,
        index_html=None if summary.index_html is None else final_dir / summary.index_html.name,
        figures=[final_dir / f.relative_to(summary.out_dir) for f in summary.figures],
    )


ROBUSTNESS_COMMAND = "assc-verify robustness --out robustness && assc-verify report --robustness robustness"


def read_robustness(folder: Path | None) -> dict[str, Any] | None:
    """The ``robustness.json`` of a sweep folder, or None without a folder.

    Raises:
        OptionError: no readable sweep there.
    """
    if folder is None:
        return None
    from assc_verify.files import read_user_text
    from assc_verify.robustness.tasks import check_sweep_json

    path = Path(folder) / "robustness.json"
    try:
        data = json.loads(read_user_text(path, "robustness"))
    except (OptionError, json.JSONDecodeError, RecursionError) as exc:
        why = exc.reason if isinstance(exc, OptionError) else f"not JSON ({exc.__class__.__name__})"
        raise OptionError("robustness", str(folder), f"no readable robustness.json there: {why}") from None
    bad = check_sweep_json(data)
    if bad is not None:
        raise OptionError("robustness", str(folder), f"robustness.json: {bad}")
    return data


def _robustness_cell(sweep: dict[str, Any] | None, claim: Claim) -> str:
    if sweep is None:
        return "not swept"
    for c in sweep["claims"]:
        if c.get("id") == claim.id:
            text = str(c.get("summary", ""))
            if c.get("default_verdict") != claim.verdict:
                text += f"; the sweep's own default run gives {c.get('default_verdict')} (fewer seeds or examples)"
            if c.get("figure"):
                text += f" [map]({c['figure']})"
            return text
    return "not swept"


@contextlib.contextmanager
def _plugin_parts(robot: Robot) -> Iterator[None]:
    """The claims the robot's plug-in brings (:attr:`~assc_verify.robot.RobotPlugin.parts`), registered for this
    report only: judged on the robot in the section of the parts of your own (:func:`~assc_verify.claims.
    register_part`), unregistered after it (a part of the same name registered before is put back)."""
    from assc_verify.claims.registry import register_part, unregister_part, user_parts
    from assc_verify.plugins import plugin_parts

    added = plugin_parts(robot)
    before = user_parts()
    for part in added:
        register_part(part)
    try:
        yield
    finally:
        for part in added:
            unregister_part(part.name)
            if part.name in before:
                register_part(before[part.name])


def _write_report(out_dir: Path, final_dir: Path, opts: ReportOptions, say: Progress, robot: Robot) -> ReportSummary:
    from assc_verify import __version__
    from assc_verify._workers import default_workers
    from assc_verify.claims.parallel import run_jobs
    from assc_verify.claims.plan import plan, run_job
    from assc_verify.report.timing import Timings

    t0 = time.perf_counter()
    chosen = {k: fn for k, fn in sections.sections_for(opts).items() if k not in opts.skip}
    jobs = plan(
        list(chosen),
        sampled=opts.sampled_study and opts.robot is None,
        horizon=opts.horizon_seeds if opts.horizon_study and opts.robot is None else (),
        certified=opts.certify_slices if opts.certified_study and opts.robot is None else 0,
    )
    workers = min(opts.workers if opts.workers is not None else default_workers(), len(jobs))
    timer = Timings(say, chosen, tag=workers > 1)
    if workers > 1:
        timer.progress(f"{len(jobs)} jobs on {workers} worker processes, longest first")
    # another robot is loaded in each worker process (claims.plan.run_job); in this process it is handed over as it is
    handed = robot if opts.robot is None or workers == 1 else None
    runner: Any = run_job
    if opts.store is not None:  # every job but your own parts' reuses its stored result where inputs and code match
        from assc_verify.claims.stored import StoredJobs, job_key

        keys: dict[str, str] = {}
        for job in sorted(jobs, key=lambda j: len(j.needs)):
            if job.key != "user":
                keys[job.key] = job_key(job.key, opts, robot, {n: keys[n] for n in job.needs})
        runner = StoredJobs(run_job, Path(opts.store), keys, fresh=opts.fresh)
    values, pool = run_jobs(
        jobs, runner, (out_dir, opts, handed, workers, finish), workers=workers, on_event=timer.event
    )
    if opts.store is not None:
        from assc_verify.claims.stored import prune

        prune(Path(opts.store))
    parts = [values[key] for key in chosen]
    cc = pool["cache"]
    timer.progress(
        f"compiled code: {cc.get('disk_hits', 0):.0f} functions loaded from the disk cache, "
        f"{cc.get('compiled', 0):.0f} compiled, {cc.get('memory_hits', 0):.0f} reused in memory "
        f"({cc.get('seconds', 0.0):.1f} s in all); simulations: {cc.get('simulations_run', 0):.0f} run, "
        f"{cc.get('simulations_reused', 0):.0f} reused"
        + (
            ""
            if opts.store is None
            else f"; stored results: {cc.get('stored_reused', 0):.0f} of {len(jobs)} jobs reused, "
            f"{cc.get('stored_computed', 0):.0f} computed and stored"
            + (f", {cc.get('stored_refused', 0):.0f} refused (computed again)" if cc.get("stored_refused") else "")
            + (" (--fresh)" if opts.fresh else "")
        )
    )
    claims = [c for s in parts for c in s.claims]
    verdicts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    params = parameter_table()
    assumed = assumed_rows(params)
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    timer.progress("writing report.md and results.json")
    sweep = read_robustness(opts.robustness)
    if sweep is not None and opts.robustness is not None:  # the verdict maps sit beside the report's own figures
        for c in sweep["claims"]:
            fig = c.get("figure")
            for name in (fig, fig and str(Path(fig).with_suffix(".svg"))):  # the PNG, and its SVG with hover texts
                if name and (Path(opts.robustness) / name).is_file():
                    shutil.copy2(Path(opts.robustness) / name, out_dir / name)
    claim_rows = [
        [
            c.id,
            c.quote,
            c.where,
            f"**{c.verdict}**",
            c.evidence,
            f"[{c.figure}]({c.figure})" if c.figure else "",
            _robustness_cell(sweep, c),
        ]
        for c in claims
    ]
    param_rows = [
        [r["group"], r["name"], value_cell(r["value"]), r["unit"], r["provenance"], r["source"], r["description"]]
        for r in params
    ]
    body = _heading(opts, robot, __version__, now) + [
        "## Summary",
        "",
        f"{len(claims)} claims checked: {verdicts['confirmed']} confirmed, {verdicts['refuted']} refuted, "
        f"{verdicts['not checkable']} not checkable.",
        "",
        _robustness_summary(sweep, claims),
        "",
        "## Claims",
        "",
        markdown_table(["id", "claim", "where", "verdict", "evidence", "figure", "robustness"], claim_rows),
        "",
    ]
    for i, s in enumerate(parts, start=1):
        body += [f"## {i}. {s.title}", "", s.markdown]
    body += [
        "## Parameters",
        "",
        "Every number the checks use, with its unit and provenance (paper, liu2017, manual, assumed).",
        "",
        markdown_table(["group", "name", "value", "unit", "provenance", "source", "description"], param_rows),
        "",
        "## Assumed values",
        "",
        "These values come from no source; each is a choice of the library, and the checks that use them say so. "
        "Each has a plausible range, which `assc-verify robustness` sweeps (numerical settings keep their value).",
        "",
    ]
    body += [
        f"- `{r['name']}` = {value_cell(r['value'])} {r['unit']} "
        f"({r['group']}): {r['description']}"
        + (
            f"; plausible {fmt_g(r['plausible_low'])} to {fmt_g(r['plausible_high'])} ({r['plausible_scale']}): "
            f"{r['plausible_reason']}" + ("" if r["swept"] else " (numerical setting, not swept)")
            if r.get("plausible_low") is not None
            else ""
        )
        for r in assumed
    ]
    body += ["", "## Reproduce", "", "```", *_reproduce(opts, final_dir), "```", ""]
    report_md = out_dir / "report.md"
    report_md.write_text("\n".join(body), encoding="utf-8")
    wall = time.perf_counter() - t0
    results = {
        "paper": PAPER,
        "robot": {"name": robot.name, "joints": robot.n, "digest": robot.digest, "dynamics": robot.dynamics.name},
        "generator": {
            "name": "assc-verify",
            "version": __version__,
            "generated_utc": now,
            "python": sys.version.split()[0],
            "platform": platform.platform(),
        },
        "options": {
            "samples": opts.samples,
            "seed": opts.seed,
            "urdf": str(opts.urdf) if opts.urdf else None,
            "robustness": str(opts.robustness) if opts.robustness else None,
            **({} if opts.robot is None else {"robot": robot.name, "duration_s": opts.duration}),
            **({"skip": list(opts.skip)} if opts.skip else {}),
        },
        "robustness": None
        if sweep is None
        else {k: sweep[k] for k in ("design", "scheduler", "workers", "wall_time_s", "claims") if k in sweep},
        "summary": verdicts,
        "claims": [c.to_dict() for c in claims],
        "sections": {s.key: {"title": s.title, "figures": s.figures, **s.results} for s in parts},
        "parameters": params,
        "assumed": assumed,
        "wall_time_s": wall,
        "timings": {**timer.to_dict(), **pool},
    }
    results_json = out_dir / "results.json"
    # every file named by its name in the finished report, relative to it (out_dir is a staging folder)
    results_json.write_text(
        json.dumps(relative_to_folder(to_jsonable(results), out_dir), indent=2) + "\n", encoding="utf-8"
    )
    from assc_verify.report.findings import findings_data, render_findings

    command = _reproduce(opts, final_dir)[0] + (f" --robustness {opts.robustness}" if opts.robustness else "")
    written = json.loads(results_json.read_text())  # as written (files relative to the report): read once
    findings = findings_data(written, command)
    findings_md = out_dir / "findings.md"
    findings_md.write_text(render_findings(findings), encoding="utf-8")
    (out_dir / "findings.json").write_text(json.dumps(findings, indent=2) + "\n", encoding="utf-8")
    from assc_verify.report.html import write_html

    index_html = write_html(out_dir, written, command)
    return ReportSummary(
        out_dir=out_dir,
        report_md=report_md,
        results_json=results_json,
        findings_md=findings_md,
        figures=[out_dir / f for s in parts for f in s.figures],
        verdicts=verdicts,
        wall_time_s=wall,
        index_html=index_html,
    )


def _heading(opts: ReportOptions, robot: Robot, version: str, now: str) -> list[str]:
    """The report's title and provenance lines: the paper's, or "beyond the paper" on another robot."""
    if opts.robot is None:
        return [
            f"# Verification report: {PAPER['title']}",
            "",
            f"{PAPER['authors']}, {PAPER['venue']} ({PAPER['license']}).",
            "",
            f"Generated by assc-verify {version} on {now} with `assc-verify report` "
            f"(samples {opts.samples}, seed {opts.seed}).",
            "",
        ]
    return [
        f"# Beyond the paper: ASSC on {robot.name} ({robot.n} joints)",
        "",
        f'The verification report of {PAPER["authors"]}, "{PAPER["title"]}" ({PAPER["venue"]}), run on '
        f"{robot.name}: the same sections and the same claims, each asked of this arm. Does the design of the paper "
        "(its law, its gains, its fuzzy switching gain) work here, do its stability claims hold, does it run on the "
        "paper's rig and microcontroller? The robot is loaded from its URDF (`assc_verify.robot`), its dynamics are "
        "its own model in CasADi (checked against Pinocchio below), and the controllers are the library's n-joint "
        "laws. Where a part only means something for the paper's robot (its printed parameter table), the section "
        "says so.",
        "",
        f"Generated by assc-verify {version} on {now} with `assc-verify report --robot {opts.robot}` "
        f"(duration {opts.duration:g} s, seed {opts.seed}).",
        "",
    ]


def _reproduce(opts: ReportOptions, final_dir: Path) -> list[str]:
    """The commands that reproduce the report's numbers: the report's own, then each part's
    (:func:`assc_verify.report.common.part_commands`), then the robustness sweep's on the paper's robot."""
    skip = f" --skip {','.join(opts.skip)}" if opts.skip else ""
    parts = part_commands(opts.robot, samples=opts.samples, seed=opts.seed, duration=opts.duration)
    each = [c for key, commands in parts.items() if key not in opts.skip for c in commands]
    if opts.robot is None:
        own = f"assc-verify report --out {final_dir} --samples {opts.samples} --seed {opts.seed}{skip}"
        return [own, *each, ROBUSTNESS_COMMAND]
    own = f"assc-verify report --robot {opts.robot} --duration {opts.duration:g} --seed {opts.seed} --out "
    return [own + f"{final_dir.parent}{skip}", *each]
