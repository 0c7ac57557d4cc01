"""The report as one web page: ``index.html`` beside ``report.md``, rendered from ``results.json``.

The page is one self-contained file (every figure inline as a data URI, no script, style or font fetched from
anywhere), so that it opens from the disk (``file://``) and travels by e-mail.  It holds the report's header (the
library's version, the commit where the library is a git checkout, the date, the machine's cores and the run time),
the claims table, which sorts by any column and filters by verdict, by part of the paper and by robustness label,
each row opening its evidence (the quote and where it stands in the paper, the evidence with its numbers, the
margin, the figure, the robustness sweep's verdict map and flip points, and the command that recomputes it), the
figures of each section, and the assumed values with their provenance.

A figure with an SVG beside its PNG (the line plots: :func:`assc_verify.drawing.save_figure`) is shown as that SVG,
inline in the page, so that it is sharp at any zoom and its hover texts work: the certified paving's boxes, the
counterexamples, the cells of the experiment's (period, K) map and the points of the sweep's verdict maps say
their coordinates and verdict under the pointer.  Each SVG's ids are prefixed with the figure's name, so that no
two figures of the page share one.  The rasters (the eigenvalue landscape) stay PNGs.  A row's figure is the
figure of the section, copied into the row when it is opened, so that the page holds each figure once.

The page is a Jinja2 template (``templates/index.html.j2``); the one script it carries, for sorting and filtering
the table, is written by hand (about fifty lines, in the template): no table library is needed for one table of
a few dozen rows, and a vendored one would be the page's largest part.
"""

from __future__ import annotations

import base64
import math
import os
import platform
import re
import subprocess
from pathlib import Path
from typing import Any

PARTS = {
    "model": ("model (Sec. 2.1, eq. 18)", "model"),
    "params": ("parameter table (Sec. 3)", "parameters"),
    "trajectory": ("trajectory (Sec. 3, eq. 19)", "trajectory"),
    "sim": ("simulation (Sec. 3.1)", "simulation"),
    "stab": ("stability (Sec. 2.4)", "stability"),
    "exp": ("experiment (Sec. 3.2)", "experiment"),
    "emb": ("microcontroller (Sec. 3.2)", "embedded"),
}
"""A claim id's part (its prefix) -> (the label the page's filter shows, the report's section that measures it)."""


def _data_uri(path: Path) -> str | None:
    """A PNG figure as a data URI, or None where the file is missing or not a PNG."""
    if not path.is_file() or path.suffix.lower() != ".png":
        return None
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


_REFERENCE = re.compile(r'(\bid="|url\(#|href="#)([^")]+)')
_ACTIVE = re.compile(r"<script|<foreignobject|\son\w+\s*=|javascript:", re.IGNORECASE)
"""What an SVG that is put inline may not hold: a script, foreign markup or an event handler (the library's
figures hold none; a sweep folder's file that does is shown as its PNG instead)."""


def inline_svg(path: Path, prefix: str) -> str | None:
    """The SVG of a figure as markup to put inline in the page (the XML declaration and doctype dropped, every id
    and every reference to one prefixed with ``prefix``), or None where the file is missing, is not an SVG, or
    holds something active (:data:`_ACTIVE`)."""
    if not path.is_file():
        return None
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    start = text.find("<svg")
    if start < 0 or _ACTIVE.search(text):
        return None
    return _REFERENCE.sub(lambda m: f"{m.group(1)}{prefix}{m.group(2)}", text[start:])


def _figure(folder: Path, name: str) -> dict[str, Any]:
    """A figure of the report's folder as the page shows it: its name, its DOM id, its inline SVG where it has
    one, else its PNG as a data URI (both None where neither file is there)."""
    fid = "fig-" + re.sub(r"[^A-Za-z0-9_-]", "_", name)
    svg = inline_svg((folder / name).with_suffix(".svg"), fid + "-")
    return {"name": name, "id": fid, "svg": svg, "uri": None if svg else _data_uri(folder / name)}


def _commit() -> str | None:
    """The library's git commit, where it runs from a git checkout (else None)."""
    here = Path(__file__).resolve().parents[2]
    if not (here / ".git").exists():
        return None
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _margin(value: Any) -> tuple[str, str]:
    """(the margin as the table shows it, as its sort key reads it): results.json writes an infinite margin as
    the string "inf" or "-inf"; none, or NaN, is empty (sorted last)."""
    try:
        m = float(value)
    except (TypeError, ValueError):
        return "", ""
    if math.isnan(m):
        return "", ""
    if math.isinf(m):
        return ("inf" if m > 0 else "-inf"), ("Infinity" if m > 0 else "-Infinity")
    return f"{m:.4g}", repr(m)


def _robustness(results: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """claim id -> its robustness label ("robust", "fragile" or "not swept"), the sweep's summary and its flip
    points in words (where the verdict flips, moving one assumption from the defaults)."""
    from assc_verify.robustness.flips import flip_text

    sweep = results.get("robustness") or {}
    out = {}
    for c in sweep.get("claims") or []:
        cid = c.get("id")
        if cid:
            out[cid] = {
                "label": "robust" if c.get("robust") else "fragile",
                "summary": str(c.get("summary", "")),
                "figure": c.get("figure"),
                "flips": [
                    flip_text(f) + (" (inside the plausible range)" if f.get("inside_range") else "")
                    for f in c.get("flip_points") or []
                ],
            }
    return out


def page_data(results: dict[str, Any], folder: Path, command: str) -> dict[str, Any]:
    """What the template renders, from ``results.json`` and the figures in ``folder``; ``command`` is the
    report's own command line."""
    from assc_verify.report.common import part_commands

    opts = results.get("options", {})
    robot = opts.get("robot")
    recompute = part_commands(robot, samples=opts.get("samples", 0), seed=opts.get("seed", 0),
                              duration=opts.get("duration_s"))  # fmt: skip
    figures: dict[str, dict[str, Any]] = {}
    for s in results.get("sections", {}).values():
        for f in s.get("figures", []):
            figures[f] = _figure(folder, f)
    robust = _robustness(results)
    maps = [_figure(folder, r["figure"]) for r in robust.values() if r.get("figure")]
    drawn = {f["name"]: f for f in [*figures.values(), *maps] if f["svg"] or f["uri"]}
    claims = []
    for c in results.get("claims", []):
        part = c["id"].split(".", 1)[0]
        fig = c.get("figure")
        shown, key = _margin(c.get("margin"))
        claims.append(
            {
                **c,
                "margin_text": shown,
                "margin_key": key,
                "part": part,
                "part_label": PARTS[part][0] if part in PARTS else f"{part} (your own)",
                "robustness": robust.get(c["id"], {"label": "not swept", "summary": "", "flips": [], "figure": None}),
                "figure_id": drawn[fig]["id"] if fig in drawn else None,
                "commands": [command, *(recompute.get(PARTS[part][1], []) if part in PARTS else [])],
            }
        )
    for c in claims:
        m = c["robustness"].get("figure")
        c["map_id"] = drawn[m]["id"] if m in drawn else None
    sections = [
        {"key": key, "title": s.get("title", key), "figures": [drawn[f] for f in s.get("figures", []) if f in drawn]}
        for key, s in results.get("sections", {}).items()
    ]
    if any(m["name"] in drawn for m in maps):
        sections.append(
            {"key": "robustness", "title": "Robustness: the sweep's verdict maps",
             "figures": [drawn[m["name"]] for m in maps if m["name"] in drawn]}
        )  # fmt: skip
    gen = results.get("generator", {})
    return {
        "paper": results.get("paper", {}),
        "robot": results.get("robot", {}),
        "other_robot": robot,
        "version": gen.get("version"),
        "generated": gen.get("generated_utc"),
        "python": gen.get("python"),
        "platform": gen.get("platform", platform.platform()),
        "commit": _commit(),
        "cores": os.cpu_count(),
        "wall_time_s": results.get("wall_time_s"),
        "summary": results.get("summary", {}),
        "claims": claims,
        "parts": sorted(
            {(c["part"], c["part_label"]) for c in claims},
            key=lambda p: list(PARTS).index(p[0]) if p[0] in PARTS else len(PARTS),
        ),  # fmt: skip
        "sections": sections,
        "assumed": results.get("assumed", []),
        "parameters": results.get("parameters", []),
        "command": command,
    }


def write_html(folder: Path, results: dict[str, Any], command: str) -> Path:
    """Write ``folder/index.html`` (module docstring) and return its path."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("assc_verify.report", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
    )
    html = env.get_template("index.html.j2").render(**page_data(results, folder, command))
    path = folder / "index.html"
    path.write_text(html, encoding="utf-8")
    return path
