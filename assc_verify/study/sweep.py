"""Verdicts across the assumed values: a seeded space-filling design, each point re-judging the claims.

The design (scipy.stats.qmc: scrambled Sobol or Latin hypercube) covers the plausible ranges of the
assumptions the selected claims read; every other value stays at its default.  Each (group, point) is
one task on Dask (:mod:`dask.distributed`): an embedded ``LocalCluster`` with one single-threaded worker
process per core, or an existing cluster at ``scheduler``.  A task is deterministic and its result is
stored under ``out/points/`` keyed by a hash of its inputs and the library's version, so an interrupted
sweep resumes and a rerun computes nothing new.  A worker that dies is replaced by its nanny and its
tasks are rescheduled; the result set is the serial run's.

Disturbance seeds are common to all points (common random numbers): the difference between two points
is then the assumptions' effect, not a new draw of the disturbance.

Per claim the sweep reports the verdict at the defaults, the share of points with each verdict,
whether the verdict is the same at every point (robust) or not (fragile), the sensitivity of the
verdict (fragile) or of its margin (robust) to each assumption, and for a fragile verdict the single
threshold on one assumption that best separates its verdicts.
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import math
import os
import sys
import time
import warnings
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify._check import integer
from assc_verify.errors import AsscError, InfeasibleError, OptionError
from assc_verify.study.assumptions import Assumption, Inputs
from assc_verify.study.claims import CONFIRMED, NOT_CHECKABLE, VERDICTS
from assc_verify.study.registry import ClaimGroup, select

METHODS = ("sobol", "lhs")
MAX_SAMPLES = 100_000
RBD_MIN_SAMPLES = 32  # below this, rank correlations (RBD-FAST's harmonics need the points)


# ----------------------------------------------------------------------------- design


@dataclass(frozen=True)
class Design:
    """A space-filling design over some assumptions.

    Attributes:
        method: ``"sobol"`` (scrambled) or ``"lhs"``.
        samples: number of points.
        seed: the design's seed.
        assumptions: the varied assumptions, in column order.
        unit: positions in [0, 1]^d, shape (samples, d).
    """

    method: str
    samples: int
    seed: int
    assumptions: tuple[Assumption, ...]
    unit: np.ndarray

    @property
    def values(self) -> np.ndarray:
        """The assumptions' values at each point, shape (samples, d), in their units."""
        cols = [a.value_at(self.unit[:, j]) for j, a in enumerate(self.assumptions)]
        return np.column_stack(cols) if cols else np.zeros((self.samples, 0))

    def point(self, i: int) -> dict[str, float]:
        return self.points()[i]

    def points(self) -> list[dict[str, float]]:
        """Every point as name -> value (the values computed once for all of them)."""
        names = [a.name for a in self.assumptions]
        return [dict(zip(names, map(float, row), strict=True)) for row in self.values]


def make_design(assumptions: Sequence[Assumption], samples: int, seed: int = 0, method: str = "sobol") -> Design:
    """A seeded design of ``samples`` points over the assumptions' ranges."""
    from scipy.stats import qmc

    samples = integer("samples", samples, 2, MAX_SAMPLES)
    seed = integer("seed", seed, 0)
    if method not in METHODS:
        raise OptionError("method", method, f"must be one of {', '.join(METHODS)}")
    d = len(assumptions)
    if d == 0:
        raise OptionError("claims", "", "the selected claims depend on no assumption to sweep")
    if method == "sobol":
        with warnings.catch_warnings():  # balance needs a power of 2; any count is still space-filling
            warnings.simplefilter("ignore", UserWarning)
            unit = qmc.Sobol(d, scramble=True, seed=seed).random(samples)
    else:
        unit = qmc.LatinHypercube(d, seed=seed).random(samples)
    return Design(method, samples, seed, tuple(assumptions), unit)


# ----------------------------------------------------------------------------- tasks


def _version() -> str:
    from assc_verify import __version__

    return __version__


def task_key(group: str, values: Mapping[str, float], seed: int, settings: Mapping[str, Any]) -> str:
    """Content hash of a task's inputs and the library's version (the name of its stored result)."""
    blob = json.dumps(
        {
            "group": group,
            "values": {k: repr(float(v)) for k, v in sorted(values.items())},
            "seed": seed,
            "settings": {k: repr(v) for k, v in sorted(settings.items())},
            "version": _version(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def evaluate(
    judge: Callable[..., Any],
    values: Mapping[str, float],
    seed: int,
    settings: Mapping[str, Any],
    claim_ids: Sequence[str] = (),
) -> dict:
    """One task: the claims ``judge`` gives at these values, as verdicts and margins (runs in a worker).

    Values that no rigid body realises (:class:`~assc_verify.errors.InfeasibleError`, e.g. printed kappas
    moved past the feasibility boundary) are a finding about the point, not an error of the sweep: each of
    ``claim_ids`` is "not checkable" there, and the result says why under ``infeasible``.
    """
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # A Dask worker's own threads draw from the global `random` (heartbeat jitter) while hypothesis
        # builds an example, which hypothesis takes for a strategy using `random`; the searches do not.
        warnings.filterwarnings("ignore", message="Do not use the `random` module inside strategies")
        try:
            claims = judge(Inputs(dict(values)), seed=seed, **dict(settings))
        except InfeasibleError as exc:
            if not claim_ids:
                raise
            return {
                "claims": {cid: {"verdict": NOT_CHECKABLE, "margin": None} for cid in claim_ids},
                "wall_s": time.perf_counter() - t0,
                "infeasible": str(exc),
            }
    return {
        "claims": {
            c.id: {"verdict": c.verdict, "margin": None if c.margin is None else float(c.margin)} for c in claims
        },
        "wall_s": time.perf_counter() - t0,
    }


def warm_up(group_names: Sequence[str]) -> float:
    """Load the compiled closed loops in this process, so that compilation stays out of the tasks' timing."""
    t0 = time.perf_counter()
    if "sim" in group_names:
        from assc_verify.simulation import Scenario
        from assc_verify.simulation.run import simulate

        for name in ("assc", "asc"):
            simulate(name, Scenario(duration=0.02, convergence_time=0.01, load_time=0.01))
    return time.perf_counter() - t0


class StoredResultWarning(UserWarning):
    """A stored task result failed its check (schema or checksum) and was computed again."""


def _digest(key: str, result: dict) -> str:
    """The checksum a stored result carries: SHA-256 of its task key and its content (canonical JSON)."""
    return hashlib.sha256(json.dumps({"key": key, "result": result}, sort_keys=True).encode()).hexdigest()


def _store(path: Path, key: str, result: dict) -> None:
    """Keep a task's result on disk (atomically); where it cannot be (a folder squats its name, the disk is
    full), the sweep goes on with the result in memory and says so once per file."""
    tmp = path.with_suffix(".tmp")
    record = {"key": key, "sha256": _digest(key, result), "result": result}
    try:
        tmp.write_text(json.dumps(record, sort_keys=True), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        warnings.warn(
            f"the result of task {key} cannot be stored ({exc.strerror or exc}); it is used without being kept",
            StoredResultWarning,
            stacklevel=2,
        )


def _check_result(result: Any, claim_ids: Sequence[str]) -> str | None:
    """Why a task result does not have the shape :func:`evaluate` gives its group (None if it does)."""
    if not isinstance(result, dict) or not {"claims", "wall_s"} <= set(result) <= {"claims", "wall_s", "infeasible"}:
        return "not a task result (expected the keys claims and wall_s)"
    if not isinstance(result.get("infeasible", ""), str):
        return "its infeasibility note is not text"
    wall = result["wall_s"]
    if isinstance(wall, bool) or not isinstance(wall, (int, float)) or not math.isfinite(wall) or wall < 0:
        return f"wall_s is {wall!r}, not a time in seconds"
    claims = result["claims"]
    if not isinstance(claims, dict) or set(claims) != set(claim_ids):
        return "its claims are not the group's claims"
    for cid, c in claims.items():
        if not isinstance(c, dict) or set(c) != {"verdict", "margin"} or c["verdict"] not in VERDICTS:
            return f"claim {cid} has no known verdict"
        m = c["margin"]
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m)):
            return f"claim {cid}'s margin is {m!r}, not a finite number"
    return None


def check_sweep_json(data: Any) -> str | None:
    """Why a ``robustness.json`` is not one :meth:`SweepResult.to_dict` wrote, in what the report reads of it
    (None if it is): the design's method, samples, seed and assumptions, and per claim its id, group,
    default verdict, shares, robustness, summary and figure (a file name in the sweep's folder, or null)."""
    if (
        not isinstance(data, dict)
        or not isinstance(data.get("design"), dict)
        or not isinstance(data.get("claims"), list)
    ):
        return "not the output of 'assc-verify robustness' (no design and claims)"
    d = data["design"]
    if not isinstance(d.get("method"), str) or not isinstance(d.get("assumptions"), list):
        return "its design has no method or assumptions"
    for k in ("samples", "seed"):
        if isinstance(d.get(k), bool) or not isinstance(d.get(k), int) or d[k] < 0:
            return f"its design's {k} is {d.get(k)!r}, not a whole number"
    for i, c in enumerate(data["claims"]):
        if not isinstance(c, dict):
            return f"claims[{i}] is {c!r}, not a claim"
        if not isinstance(c.get("id"), str) or not isinstance(c.get("group"), str):
            return f"claims[{i}] has no id or group"
        if c.get("default_verdict") not in VERDICTS:
            return f"claim {c['id']}'s default verdict {c.get('default_verdict')!r} is not a verdict"
        if not isinstance(c.get("robust"), bool) or not isinstance(c.get("summary"), str):
            return f"claim {c['id']} has no robust flag or summary"
        shares = c.get("shares")
        if not isinstance(shares, dict) or any(
            k not in VERDICTS or isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= 1
            for k, v in shares.items()
        ):
            return f"claim {c['id']}'s shares are not fractions of verdicts"
        fig = c.get("figure")
        if fig is not None and (not isinstance(fig, str) or Path(fig).name != fig or fig.startswith(".")):
            return f"claim {c['id']}'s figure {fig!r} is not a file name in the sweep's folder"
    return None


def load_stored(path: Path, key: str, claim_ids: Sequence[str]) -> tuple[dict | None, str | None]:
    """A stored task result, verified before use: (result, None), or (None, why it was refused).

    A file is used only if it is a regular UTF-8 JSON file holding this task's key, a result of the group's
    shape (:func:`_check_result`) and the checksum of both (:func:`_digest`); anything else (a torn or edited
    file, another task's result, a result of another version's shape) is refused and the task computed again.
    """
    from assc_verify.files import read_user_text

    try:
        record = json.loads(read_user_text(path, "points"))
    except (AsscError, json.JSONDecodeError, RecursionError) as exc:
        return None, f"unreadable ({exc.__class__.__name__})"
    if not isinstance(record, dict) or set(record) != {"key", "sha256", "result"}:
        return None, "not a stored task result"
    if record["key"] != key:
        return None, "stored under another task's key"
    why = _check_result(record["result"], claim_ids)
    if why is not None:
        return None, why
    if record["sha256"] != _digest(key, record["result"]):
        return None, "its checksum does not match its content (edited or corrupted)"
    return record["result"], None


# ----------------------------------------------------------------------------- analysis


@dataclass
class ClaimRobustness:
    """The sweep's finding on one claim (``to_dict`` is the JSON of ``assc-verify robustness``)."""

    id: str
    group: str
    default_verdict: str
    shares: dict[str, float]
    robust: bool
    sensitivity: list[dict[str, Any]]
    sensitivity_of: str
    boundary: str | None
    boundary_rule: dict[str, Any] | None
    points: int
    figure: str | None = None

    def summary(self) -> str:
        """One line for the report's claims table."""
        if self.robust:
            return f"robust ({self.default_verdict} at all {self.points} points)"
        other = max((v for v in self.shares if v != self.default_verdict), key=lambda v: self.shares[v])
        top = [s["assumption"] for s in self.sensitivity[:2] if s["index"] > 0]
        text = f"fragile: {other} at {self.shares[other]:.0%} of points, flips with {' and '.join(top) or '?'}"
        if self.boundary:
            text += f" (best single threshold: {self.boundary})"
        return text

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "group": self.group,
            "default_verdict": self.default_verdict,
            "shares": self.shares,
            "robust": self.robust,
            "sensitivity": self.sensitivity,
            "sensitivity_of": self.sensitivity_of,
            "boundary": self.boundary,
            "boundary_rule": self.boundary_rule,
            "points": self.points,
            "summary": self.summary(),
            "figure": self.figure,
        }


def sensitivity(design: Design, y: np.ndarray, seed: int = 0) -> tuple[str, list[dict[str, Any]]]:
    """Indices of each assumption on the output ``y`` (one value per point), most influential first.

    RBD-FAST first-order indices (SALib) from the design's own points when there are at least
    :data:`RBD_MIN_SAMPLES`, else the absolute Spearman rank correlation (scipy).  A constant output
    has no sensitivity to anything (every index 0).
    """
    names = [a.name for a in design.assumptions]
    method = "rbd_fast" if design.samples >= RBD_MIN_SAMPLES else "spearman"
    y = np.asarray(y, dtype=float)
    if np.ptp(y) == 0 or not np.all(np.isfinite(y)):
        finite = np.isfinite(y)
        if finite.sum() < 3 or np.ptp(y[finite]) == 0:
            return method, [{"assumption": n, "index": 0.0} for n in names]
        y = np.where(finite, y, np.nanmax(np.abs(y[finite])) * np.sign(np.nan_to_num(y, posinf=1, neginf=-1)))
    if method == "rbd_fast":
        from SALib.analyze import rbd_fast

        problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
        M = max(1, min(10, design.samples // 8))
        with np.errstate(invalid="ignore", divide="ignore"):  # a resample of a flat output has no variance
            res = rbd_fast.analyze(problem, design.unit, y, M=M, num_resamples=20, seed=seed)
        idx = [max(0.0, float(v)) if np.isfinite(v) else 0.0 for v in res["S1"]]
    else:
        from scipy.stats import spearmanr

        idx = []
        for j in range(len(names)):
            rho = spearmanr(design.unit[:, j], y).statistic if np.ptp(design.unit[:, j]) > 0 else 0.0
            idx.append(abs(float(rho)) if np.isfinite(rho) else 0.0)
    rows = [{"assumption": n, "index": i} for n, i in zip(names, idx, strict=True)]
    return method, sorted(rows, key=lambda r: -r["index"])


def best_threshold(design: Design, confirmed: np.ndarray) -> dict[str, Any] | None:
    """The rule ``confirmed iff x < t`` (or ``x > t``) on one assumption that matches the most points."""
    best = None
    vals = design.values
    n = confirmed.size
    for j, a in enumerate(design.assumptions):
        order = np.argsort(vals[:, j], kind="stable")
        x, c = vals[order, j], confirmed[order].astype(int)
        below_conf = np.concatenate([[0], np.cumsum(c)])  # confirmed among the first k
        total = c.sum()
        for k in range(1, n):
            if x[k] == x[k - 1]:
                continue
            # rule "confirmed when x < t": first k confirmed, rest refuted
            lower = below_conf[k] + (n - k) - (total - below_conf[k])
            upper = (k - below_conf[k]) + (total - below_conf[k])
            t = math.sqrt(x[k - 1] * x[k]) if a.scale == "log" else 0.5 * (x[k - 1] + x[k])
            for hits, side in ((lower, "<"), (upper, ">")):
                if best is None or hits > best["matches"]:
                    best = {
                        "assumption": a.name,
                        "side": side,
                        "threshold": float(t),
                        "unit": a.unit,
                        "matches": int(hits),
                    }
    if best is not None:
        best["points"] = int(n)
    return best


def _rule_text(rule: dict[str, Any]) -> str:
    unit = "" if rule["unit"] in ("1", "") else f" {rule['unit']}"
    return (
        f"{CONFIRMED} when {rule['assumption']} {rule['side']} {rule['threshold']:.3g}{unit}, "
        f"{rule['matches']} of {rule['points']} points"
    )


def analyse_claim(
    cid: str, group: str, design: Design, results: list[dict], default: dict, seed: int = 0
) -> ClaimRobustness:
    """The robustness of one claim from the design's results and the default point's."""
    verdicts = [r["claims"][cid]["verdict"] for r in results]
    dv = default["claims"][cid]["verdict"]
    count = Counter(verdicts)
    shares = {v: count[v] / len(verdicts) for v in VERDICTS if count[v]}
    robust = set(verdicts) == {dv}
    if robust:
        margins = [r["claims"][cid]["margin"] for r in results]
        if all(m is not None for m in margins):
            method, sens = sensitivity(design, np.array(margins, dtype=float), seed)
            of = "margin"
        else:
            method, sens = sensitivity(design, np.zeros(len(results)), seed)
            of = "verdict"
        rule = None
    else:
        confirmed = np.array([v == CONFIRMED for v in verdicts])
        method, sens = sensitivity(design, confirmed.astype(float), seed)
        of = "verdict"
        rule = best_threshold(design, confirmed)
    for s in sens:
        s["method"] = method
    return ClaimRobustness(
        cid, group, dv, shares, robust, sens, of, None if rule is None else _rule_text(rule), rule, len(results)
    )


# ----------------------------------------------------------------------------- the sweep


@dataclass
class SweepResult:
    """What :func:`sweep` found (``to_dict`` is the JSON of ``assc-verify robustness --json``)."""

    design: Design
    sensitivity_method: str
    scheduler: str
    workers: int
    wall_time_s: float
    points_computed: int
    points_from_cache: int
    claims: list[ClaimRobustness]
    groups: dict[str, dict[str, Any]]
    results: dict[str, list[dict]] = field(repr=False, default_factory=dict)
    defaults: dict[str, dict] = field(repr=False, default_factory=dict)
    task_seconds: dict[str, list[float]] = field(repr=False, default_factory=dict)
    points_rejected: dict[str, str] = field(default_factory=dict)
    """Stored results that failed their check (file name -> why) and were computed again."""

    def claim(self, cid: str) -> ClaimRobustness:
        for c in self.claims:
            if c.id == cid:
                return c
        raise OptionError("claim", cid, "not in this sweep")

    def verdict_table(self) -> dict[str, list[str]]:
        """Claim id -> verdict at each design point (what two runs must agree on)."""
        out = {}
        for c in self.claims:
            out[c.id] = [r["claims"][c.id]["verdict"] for r in self.results[c.group]]
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "design": {
                "method": self.design.method,
                "samples": self.design.samples,
                "seed": self.design.seed,
                "sensitivity_method": self.sensitivity_method,
                "assumptions": [
                    {k: a.to_dict()[k] for k in ("name", "low", "high", "scale", "default", "unit", "provenance")}
                    for a in self.design.assumptions
                ],
            },
            "scheduler": self.scheduler,
            "workers": self.workers,
            "wall_time_s": self.wall_time_s,
            "points_computed": self.points_computed,
            "points_from_cache": self.points_from_cache,
            "points_rejected": dict(self.points_rejected),
            "groups": self.groups,
            "claims": [c.to_dict() for c in self.claims],
        }


def _parse_ranges(ranges: Mapping[str, Any] | None, table: dict[str, Assumption]) -> dict[str, Assumption]:
    out = dict(table)
    if ranges is not None and not isinstance(ranges, Mapping):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError("ranges", ranges, "a mapping name -> (low, high[, scale])")
    for name, rng in (ranges or {}).items():
        if name not in table:
            raise OptionError("range", name, f"unknown assumption; known: {', '.join(sorted(table))}")
        if not isinstance(rng, (tuple, list)) or len(rng) not in (2, 3):
            raise OptionError("range", rng, f"{name}: give (low, high) or (low, high, scale)")
        try:
            ranged = table[name].with_range(*rng)
        except (AsscError, TypeError, ValueError) as exc:
            reason = getattr(exc, "reason", str(exc))
            raise OptionError("range", f"{name}={':'.join(map(str, rng))}", reason) from None
        out[name] = _valid_range(ranged)
    return out


def _valid_range(a: Assumption) -> Assumption:
    """``a`` if every value of its range is one its bundle accepts: both ends are built into the bundle (the
    bundles' checks are bounds, so the ends decide), before any task runs.

    Raises:
        OptionError: under ``range``, naming the range and the end the bundle refuses, with its reason.
    """
    prefix = a.name.split(".", 1)[0]
    with np.errstate(all="ignore"):  # an overflow is the finding here, not a warning
        values = a.value_at(np.linspace(0.0, 1.0, 9))
    if not np.all(np.isfinite(values)):
        raise OptionError("range", f"{a.name}={a.low:g}:{a.high:g}", "is too wide: its values overflow a double")
    for end in (a.low, a.high):
        try:
            Inputs({a.name: end})._bundle(prefix)
        except AsscError as exc:
            reason = getattr(exc, "reason", str(exc))
            raise OptionError(
                "range", f"{a.name}={a.low:g}:{a.high:g}", f"{a.name} = {end:g} is not a value it may take ({reason})"
            ) from None
    return a


def sweep(
    claims: str | Sequence[str] | None = None,
    *,
    samples: int = 64,
    seed: int = 0,
    method: str = "sobol",
    workers: int | None = None,
    scheduler: str | None = None,
    serial: bool = False,
    out: str | os.PathLike[str] | None = None,
    printing_precision: bool = False,
    ranges: Mapping[str, Any] | None = None,
    settings: Mapping[str, Mapping[str, Any]] | None = None,
    progress: bool = True,
    figures: bool = True,
    on_start: Callable[[Any], None] | None = None,
) -> SweepResult:
    """Re-judge the selected claims over a design of the assumptions they read.

    Args:
        claims: comma-separated patterns on claim ids (default every claim a group can re-judge).
        samples: design points.
        seed: the design's seed and the disturbance seed of every point.
        method: ``"sobol"`` or ``"lhs"``.
        workers: worker processes of the embedded LocalCluster (default: the machine's cores).
        scheduler: address of an existing Dask scheduler (``tcp://HOST:PORT``) instead.
        serial: run every task in this process, without Dask (the reference the Dask runs must equal).
        out: folder of the stored task results and the figures (default: none stored).
        printing_precision: also vary the paper's printed kappas within their printing precision.
        ranges: name -> (low, high[, scale]) to replace a plausible range (refused if it excludes the default).
        settings: group name -> keyword arguments for its judge (e.g. ``{"sim": {"seeds": (0, 1)}}``).
        progress: a progress bar on stderr.
        figures: draw each fragile claim's verdict map into ``out``.
        on_start: called with the Dask client once the tasks are submitted (tests kill a worker here).
    """
    from assc_verify.study.assumptions import assumption_table

    samples = integer("samples", samples, 2, MAX_SAMPLES)
    seed = integer("seed", seed, 0)
    if workers is not None:
        workers = integer("workers", workers, 1, 1024)
    if scheduler is not None and (not isinstance(scheduler, str) or "://" not in scheduler):
        raise OptionError("scheduler", scheduler, "must be an address like tcp://HOST:PORT")
    chosen = select(claims)
    table = _parse_ranges(ranges, assumption_table(printing_precision=printing_precision))
    names: list[str] = []
    for g, _ids in chosen.values():
        names += list(g.inputs)
        if printing_precision and g.kappas:
            names += [n for n in table if n.startswith("model.kappa")]
    names = list(dict.fromkeys(n for n in names if table[n].swept))
    design = make_design([table[n] for n in names], samples, seed, method)
    group_settings = {g.name: dict(g.settings) for g, _ in chosen.values()}
    if settings is not None and not isinstance(settings, Mapping):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError("settings", settings, "a mapping group -> {keyword: value}")
    for gname, extra in (settings or {}).items():
        if gname not in group_settings:
            raise OptionError("settings", gname, f"not a selected group; selected: {', '.join(group_settings)}")
        if not isinstance(extra, Mapping):
            raise OptionError("settings", gname, "give a mapping of the judge's keywords")
        judge = chosen[gname][0].judge
        accepted = set(inspect.signature(judge).parameters) - {"inputs", "seed"}
        unknown = sorted(set(extra) - accepted)
        if unknown:
            raise OptionError(
                "settings",
                f"{gname}.{unknown[0]}",
                f"not a setting of {gname}; its settings: {', '.join(sorted(accepted))}",
            )
        group_settings[gname].update(extra)

    store = None
    if out is not None:
        from assc_verify.files import prepare_out_dir

        prepare_out_dir(out, option="out")  # a file there, or a folder that cannot be written: bad input
        store = prepare_out_dir(Path(out) / "points", option="out")

    tasks: list[tuple[str, int, dict[str, float], ClaimGroup]] = []  # (group, point index or -1, values, group)
    points = design.points()
    for g, _ids in chosen.values():
        own = _group_inputs(g, names)
        tasks.append((g.name, -1, {}, g))  # the defaults
        for i, point in enumerate(points):
            tasks.append((g.name, i, {k: v for k, v in point.items() if k in own}, g))
    keys = [task_key(gn, vals, seed, group_settings[gn]) for gn, _, vals, _ in tasks]
    results: dict[str, dict] = {}
    rejected: dict[str, str] = {}  # stored file -> why it was not used
    if store is not None:
        for k, (_gn, _i, _vals, g) in zip(keys, tasks, strict=True):
            f = store / f"{k}.json"
            if f.exists() or f.is_symlink():
                stored, why = load_stored(f, k, g.claim_ids)
                if stored is not None:
                    results[k] = stored
                else:
                    rejected[f.name] = str(why)
        if rejected:
            first = next(iter(rejected.items()))
            warnings.warn(
                f"{len(rejected)} stored result(s) in {store} failed their check and are computed again "
                f"(first: {first[0]}: {first[1]})",
                StoredResultWarning,
                stacklevel=2,
            )
    from_cache = len(results)
    todo = [(k, t) for k, t in zip(keys, tasks, strict=True) if k not in results]
    t0 = time.perf_counter()
    used_workers, where = 1, "serial"
    if todo and serial:
        warm_up([t[0] for _, t in todo])
        bar = _bar(len(todo), progress)
        for k, (gn, _i, vals, g) in todo:
            _record(results, store, k, evaluate(g.judge, vals, seed, group_settings[gn], g.claim_ids))
            bar.update(1)
        bar.close()
    elif todo:
        used_workers, where = _run_dask(
            todo, results, store, seed, group_settings, workers, scheduler, progress, on_start
        )
    elif not serial:
        where = scheduler or "local"
        used_workers = 0
    wall = time.perf_counter() - t0

    by_group: dict[str, list[dict]] = {}
    defaults: dict[str, dict] = {}
    seconds: dict[str, list[float]] = {}
    for k, (gn, i, _vals, _g) in zip(keys, tasks, strict=True):
        if i < 0:
            defaults[gn] = results[k]
        else:
            by_group.setdefault(gn, []).append(results[k])
            seconds.setdefault(gn, []).append(results[k]["wall_s"])
    found = []
    method_name = "rbd_fast" if samples >= RBD_MIN_SAMPLES else "spearman"
    for g, ids in chosen.values():
        sub = _subdesign(design, _group_inputs(g, names))
        for cid in ids:
            found.append(analyse_claim(cid, g.name, sub, by_group[g.name], defaults[g.name], seed))
    res = SweepResult(
        design,
        method_name,
        where,
        used_workers,
        wall,
        len(todo),
        from_cache,
        found,
        {
            g.name: {
                "inputs": [n for n in names if n in _group_inputs(g, names)],
                "settings": {k: list(v) if isinstance(v, tuple) else v for k, v in group_settings[g.name].items()},
                "mean_task_s": float(np.mean(seconds[g.name])) if seconds.get(g.name) else None,
            }
            for g, _ in chosen.values()
        },
        by_group,
        defaults,
        seconds,
        rejected,
    )
    if figures and out is not None:
        for c in res.claims:
            if not c.robust:
                c.figure = verdict_map(res, c.id, Path(out) / f"robustness_{c.id.replace('.', '_')}.png").name
    if out is not None:
        (Path(out) / "robustness.json").write_text(json.dumps(res.to_dict(), indent=2) + "\n", encoding="utf-8")
    return res


def _group_inputs(g: ClaimGroup, names: list[str]) -> set[str]:
    """The swept assumptions one group reads: its own, and the plant's kappas where it reads them."""
    return set(g.inputs) | ({n for n in names if n.startswith("model.kappa")} if g.kappas else set())


def _subdesign(design: Design, keep: set[str]) -> Design:
    """The design restricted to the columns one group reads (its sensitivity is taken over those)."""
    cols = [j for j, a in enumerate(design.assumptions) if a.name in keep]
    return Design(
        design.method, design.samples, design.seed, tuple(design.assumptions[j] for j in cols), design.unit[:, cols]
    )


def _bar(total: int, enabled: bool):
    """The sweep's progress bar on stderr."""
    from tqdm import tqdm

    return tqdm(total=total, file=sys.stderr, disable=not enabled, desc="robustness", unit="task")


def _record(results: dict[str, dict], store: Path | None, key: str, result: dict) -> None:
    """Keep a task's result, and store it (atomically) where the sweep has a folder."""
    results[key] = result
    if store is not None:
        _store(store / f"{key}.json", key, result)


def _run_dask(todo, results, store, seed, group_settings, workers, scheduler, progress, on_start) -> tuple[int, str]:
    from dask.distributed import as_completed

    from assc_verify.cluster import dask_client

    with dask_client(workers, scheduler) as (client, where):
        client.run(warm_up, sorted({t[0] for _, t in todo}))
        used = len(client.nthreads())
        by_key = {}
        futures = []
        for k, (gn, _i, vals, g) in todo:
            fut = client.submit(
                evaluate, g.judge, vals, seed, group_settings[gn], g.claim_ids, key=f"assc-verify-{k}", retries=3
            )
            by_key[fut.key] = k
            futures.append(fut)
        if on_start is not None:
            on_start(client)
        bar = _bar(len(futures), progress)
        for fut in as_completed(futures):
            _record(results, store, by_key[fut.key], fut.result())
            bar.update(1)
        bar.close()
    return used, where


# ----------------------------------------------------------------------------- figures


def verdict_map(res: SweepResult, cid: str, path: Path) -> Path:
    """A fragile claim's verdict at each point over its two most influential assumptions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = res.claim(cid)
    g = res.groups[c.group]
    sub = _subdesign(res.design, set(g["inputs"]))
    top = [s["assumption"] for s in c.sensitivity[:2]]
    if len(top) < 2:
        top = (top + [a.name for a in sub.assumptions if a.name not in top])[:2]
    cols = [next(j for j, a in enumerate(sub.assumptions) if a.name == n) for n in top]
    vals = sub.values
    verdicts = [r["claims"][cid]["verdict"] for r in res.results[c.group]]
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    colours = {"confirmed": "tab:green", "refuted": "tab:red", "not checkable": "tab:grey"}
    for v in VERDICTS:
        m = np.array([x == v for x in verdicts])
        if m.any():
            ax.scatter(vals[m, cols[0]], vals[m, cols[1]], c=colours[v], label=v, s=28, edgecolors="k", linewidths=0.3)
    a0, a1 = sub.assumptions[cols[0]], sub.assumptions[cols[1]]
    ax.scatter(
        [a0.default], [a1.default], marker="*", s=220, c="gold", edgecolors="k", label=f"default ({c.default_verdict})"
    )
    if c.boundary_rule and c.boundary_rule["assumption"] in (a0.name, a1.name):
        t = c.boundary_rule["threshold"]
        (ax.axvline if c.boundary_rule["assumption"] == a0.name else ax.axhline)(t, ls="--", c="k", lw=1)
    for setter, a in ((ax.set_xscale, a0), (ax.set_yscale, a1)):
        setter("log" if a.scale == "log" else "linear")
    ax.set_xlabel(f"{a0.name} [{a0.unit}]")
    ax.set_ylabel(f"{a1.name} [{a1.unit}]")
    shares = ", ".join(f"{v} {x:.0%}" for v, x in c.shares.items())
    ax.set_title(f"{cid}: {shares} of {c.points} points", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
