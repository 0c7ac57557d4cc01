"""What every part of the report shares: the paper it checks, the report's options, the context a section
receives, a section's result, and the formatting of its tables and numbers."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from assc_verify.claims.core import Claim
from assc_verify.errors import OptionError
from assc_verify.robot import Robot

Progress = Callable[[str], None]

PAPER = {
    "title": "Adaptive synchronous sliding control for a robot manipulator based on neural networks and fuzzy logic",
    "authors": "Dien Nguyen Duc, Thong Vu Viet",
    "venue": "International Journal of Electrical and Computer Engineering (IJECE) 14(3), 2024",
    "license": "CC BY-SA 4.0",
}


SECTION_KEYS = ("model", "parameters", "trajectory", "simulation", "stability", "experiment", "embedded")
"""The report's sections, in the order they appear (:data:`assc_verify.report.sections.SECTIONS` renders each)."""


@dataclass(frozen=True)
class ReportOptions:
    """What the report computes.

    Attributes:
        samples: random samples of the model cross-check.
        seed: seed of every random generator of the report.
        urdf: URDF to check (default: the library's Scorbot-ER).
        robustness: folder of a robustness sweep (``assc-verify robustness --out DIR``) whose findings fill
            the claims table's robustness column; without it the column says "not swept".
        batch_seeds: disturbance seeds of the seeded ASSC and ASC runs.
        stability_examples: hypothesis examples per counterexample search.
        sampled_study: compute the sampled-data limit (bisections on the compiled engine, confirmed on the
            reference engine).
        horizon_study: run ASSC over a long horizon for the weights' boundedness (``stab.uub_practice``).
        horizon_duration, horizon_seeds: that horizon [s] and its disturbance seeds.
        certified_study: certify the UUB argument's constants and corrected bound (``stab.uub_certified``;
            :mod:`assc_verify.stability.certified`).
        certify_boxes, certify_slices: eps_m's branch and bound, ``certify_slices`` jobs over slices of t with
            ``certify_boxes`` boxes each.
        workers: processes the report's jobs run in (default: the machine's cores, at most 2; 1: all in
            this process, one after another).  The numbers do not depend on it.
        robot: another robot than the paper's (a plug-in's or an example-robot-data name, or a URDF file): the
            report is then the same sections asked of that robot; None for the paper's robot.
        duration: simulated time of the runs on another robot [s].
        skip: sections left out (their keys, :data:`SECTION_KEYS`, e.g.
            ``("experiment", "embedded")``); their claims are then not judged.
        store: folder of the jobs' stored results (:mod:`assc_verify.claims.stored`): a job whose inputs and code
            are those of a stored result reuses it, and every job computed is stored there; None (the default of
            the API; ``assc-verify report`` stores under the cache folder) stores nothing.
        fresh: compute every job even where a stored result would serve (and store it again).
    """

    samples: int = 2000
    seed: int = 0
    urdf: Path | None = None
    robustness: Path | None = None
    batch_seeds: tuple[int, ...] = tuple(range(20))
    stability_examples: int = 300
    sampled_study: bool = True
    horizon_study: bool = True
    horizon_duration: float = 1000.0
    horizon_seeds: tuple[int, ...] = (0, 1, 2, 3)
    certified_study: bool = True
    certify_boxes: int = 2000
    certify_slices: int = 2
    workers: int | None = None
    robot: str | None = None
    duration: float = 50.0
    skip: tuple[str, ...] = ()
    store: Path | None = None
    fresh: bool = False

    def __post_init__(self) -> None:
        if self.store is not None and not isinstance(self.store, (str, Path)):
            raise OptionError("store", self.store, "must be a folder path or None")
        if not isinstance(self.fresh, bool):
            raise OptionError("fresh", self.fresh, "must be True or False")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise OptionError("samples", self.samples, "must be an integer >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise OptionError("seed", self.seed, "must be an integer >= 0")
        from assc_verify._check import integer
        from assc_verify.model.crosscheck import MAX_SAMPLES

        # refused here, before any job starts (the model section would refuse it last, in a worker)
        integer("samples", self.samples, 1, MAX_SAMPLES, "about 5 KB of arrays per sample")
        if self.workers is not None and (
            isinstance(self.workers, bool) or not isinstance(self.workers, int) or not 1 <= self.workers <= 64
        ):
            raise OptionError("workers", self.workers, "must be an integer from 1 to 64 (or None for the default)")
        if self.robot is not None:
            if not isinstance(self.robot, str) or not self.robot.strip():
                raise OptionError("robot", self.robot, "must be a robot name or a URDF path (or None for the paper's)")
            if self.urdf is not None or self.robustness is not None:
                raise OptionError("robot", self.robot, "cannot be combined with urdf or robustness (the paper's)")
        if not isinstance(self.skip, tuple) or not all(isinstance(k, str) for k in self.skip):
            raise OptionError("skip", self.skip, "must be a tuple of section names")
        for k in self.skip:
            if k not in SECTION_KEYS:
                raise OptionError("skip", k, f"is not a section; they are {', '.join(SECTION_KEYS)}")
        if len(self.skip) >= len(SECTION_KEYS):
            raise OptionError("skip", ",".join(self.skip), "leaves no section to run")
        if (
            isinstance(self.duration, bool)
            or not isinstance(self.duration, (int, float))
            or not 0 < self.duration < 1e5
        ):
            raise OptionError("duration", self.duration, "must be a number of seconds in (0, 1e5)")
        if self.certified_study:
            integer("certify_boxes", self.certify_boxes, 1, 10**6, "about 6 ms per box")
            integer("certify_slices", self.certify_slices, 1, 64, "one job per slice of t")
        if self.horizon_study:  # refused here, before any job starts
            from assc_verify.claims.stability import shortest_horizon

            if (
                isinstance(self.horizon_duration, bool)
                or not isinstance(self.horizon_duration, (int, float))
                or not shortest_horizon() <= self.horizon_duration <= 1e5
            ):
                raise OptionError(
                    "horizon_duration", self.horizon_duration, f"must be from {shortest_horizon():g} to 1e5 s"
                )
            if not self.horizon_seeds or not all(
                isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in self.horizon_seeds
            ):
                raise OptionError("horizon_seeds", self.horizon_seeds, "must be disturbance seeds (integers >= 0)")


@dataclass(frozen=True)
class ReportContext:
    """What every section receives: the output folder, the options, the progress callback and the robot (the
    paper's, from ``opts.urdf``, or ``opts.robot``), resolved once (the URDF is read once for the whole report).

    Attributes:
        out: the folder the section writes its figures to.
        opts: the report's options.
        progress: called with one line per step.
        robot: the paper's robot (:func:`assc_verify.robots.scorbot.robot.scorbot` of ``opts.urdf``), or the
            other robot of ``opts.robot``.
        shared: values of other jobs this section reads (the stability section: ``sampled.assc`` and
            ``sampled.asc``, the sampled-data limits computed beside the other sections).
        inner_workers: worker processes a section may start itself (1 while the report's jobs already
            use every core; None: the section's own default).
    """

    out: Path
    opts: ReportOptions
    progress: Progress
    robot: Robot
    shared: dict[str, Any] = field(default_factory=dict)
    inner_workers: int | None = None


@dataclass
class Section:
    """One part of the report."""

    key: str
    title: str
    claims: list[Claim]
    markdown: str
    results: dict[str, Any]
    figures: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class ReportSummary:
    """What :func:`write_report` wrote."""

    out_dir: Path
    report_md: Path
    results_json: Path
    findings_md: Path
    figures: list[Path]
    verdicts: dict[str, int]
    wall_time_s: float
    index_html: Path | None = None
    """The report as one self-contained web page (:mod:`assc_verify.report.html`)."""


def part_commands(robot: str | None, *, samples: int, seed: int, duration: float | None = None) -> dict[str, list[str]]:
    """Each section of the report (its key, :data:`SECTION_KEYS`) -> the commands that
    recompute the numbers its claims read (the report's own command recomputes the verdicts): the one table behind
    report.md's "Reproduce" section and the web page's rows.

    Args:
        robot: None for the paper's robot, else the name ``report --robot`` was given.
        samples: the report's ``--samples``.
        seed: the report's ``--seed``.
        duration: the robot report's run length [s].
    """
    if robot is None:
        return {
            "model": [f"assc-verify crosscheck --samples {samples} --seed {seed} --json"],
            "parameters": [f"assc-verify validate-params --samples {samples} --seed {seed} --json"],
            "trajectory": ["assc-verify trajectory --rate 100 --duration 50 --json"],
            "simulation": [f"assc-verify simulate --controller {c} --json" for c in ("assc", "asc")],
            "stability": [f"assc-verify stability --seed {seed} --json"],
            "experiment": ["assc-verify experiment --json"],
            "embedded": ["assc-verify codegen --json"],
        }
    d = f" --duration {duration:g}" if duration else ""
    return {
        "model": [f"assc-verify crosscheck --engine mujoco --robot {robot} --json"],
        "trajectory": [f"assc-verify trajectory --robot {robot} --rate 100{d} --json"],
        "simulation": [
            f"assc-verify simulate --controller {c} --robot {robot}{d} --seed {seed} --json" for c in ("assc", "asc")
        ],
        "stability": [f"assc-verify stability --robot {robot} --seed {seed} --json"],
        "experiment": [f"assc-verify experiment --robot {robot}{d} --json"],
        "embedded": [f"assc-verify codegen --robot {robot} --out codegen_{Path(robot).stem} --json"],
    }


def cell(x: Any) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def value_cell(v: Any) -> str:
    """A parameter's value for a table: a choice as it is, a number to six digits."""
    return v if isinstance(v, str) else fmt_g(v, 6)


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table of these rows under this header (each cell formatted as the report's numbers are)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def fmt_g(x: float, digits: int = 4) -> str:
    """``x`` in ``%g`` style with ``digits`` significant digits."""
    return f"{x:.{digits}g}"


def how_certified(r: Any) -> str:
    """How a bound was certified, for a claim's evidence (its time is in the results, not here: a claim's text is
    the same on every run)."""
    return f"branch and bound on interval enclosures, gap {r.gap:.1%}, {r.boxes} boxes"


def bound_text(x: float, digits: int, up: bool) -> str:
    """A certified bound to ``digits`` significant digits, rounded outward (up for an upper bound, down for a lower
    one), so that the printed number is still a bound."""
    if x == 0 or not math.isfinite(x):
        return f"{x:.{digits}g}"
    step = 10.0 ** (math.floor(math.log10(abs(x))) - digits + 1)
    q = math.ceil(x / step) if up else math.floor(x / step)
    text = f"{q * step:.{digits}g}"
    while (float(text) < x) if up else (float(text) > x):  # the decimal string itself rounded back inward
        q += 1 if up else -1
        text = f"{q * step:.{digits}g}"
    return text


def fmt_angles(x: list[float]) -> str:
    return "(" + ", ".join(f"{v if abs(v) >= 5e-4 else 0.0:.3f}" for v in x) + ")"


LINK_HEADER = ["link", "mass [kg]", "centre of mass [m]", "principal inertias [kg m^2]", "min eig pseudo-inertia"]
