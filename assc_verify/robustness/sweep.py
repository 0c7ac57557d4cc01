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

import inspect
import json
import os
import sys
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify._check import integer
from assc_verify.claims.assumptions import Assumption, Inputs
from assc_verify.claims.core import VERDICTS, Part
from assc_verify.claims.registry import select
from assc_verify.errors import AsscError, OptionError
from assc_verify.robustness.design import MAX_SAMPLES, Design, make_design
from assc_verify.robustness.sensitivity import RBD_MIN_SAMPLES, ClaimRobustness, analyse_claim
from assc_verify.robustness.tasks import StoredResultWarning, evaluate, load_stored, store_result, task_key, warm_up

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
    flips: bool = False,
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
        flips: for each fragile claim (and those of :data:`~assc_verify.robustness.flips.ALWAYS`), search from the
            defaults for the value of each assumption it reads at which its verdict flips
            (:func:`assc_verify.robustness.flips.flip_points`).
        on_start: called with the Dask client once the tasks are submitted (tests kill a worker here).
    """
    from assc_verify.claims.assumptions import assumption_table

    samples = integer("samples", samples, 2, MAX_SAMPLES)
    seed = integer("seed", seed, 0)
    if workers is not None:
        workers = integer("workers", workers, 1, 1024)
    if scheduler is not None:
        from assc_verify.cluster import check_address

        check_address(scheduler)  # its form, scheme and host, before the output folder is made
    chosen = select(claims)
    table = _parse_ranges(ranges, assumption_table(printing_precision=printing_precision))
    names: list[str] = []
    for g, _ids in chosen.values():
        names += list(g.swept_inputs)
        if printing_precision and g.kappas:
            names += [n for n in table if n.startswith("model.kappa")]
    order = {n: i for i, n in enumerate(table)}  # the assumptions' own order, not the order claims declare them
    # the stated values a claim reads are not assumptions: the sweep leaves them at the paper's
    names = sorted(dict.fromkeys(n for n in names if n in table and table[n].swept), key=order.__getitem__)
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
        accepted = set(inspect.signature(chosen[gname][0].evidence).parameters) - {"inputs", "robot", "seed"}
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

    tasks: list[tuple[str, int, dict[str, float], Part]] = []  # (group, point index or -1, values, group)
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
                stored, why = load_stored(f, k, chosen[g.name][0].swept_ids)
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
            _record(results, store, k, evaluate(g.judge, vals, seed, group_settings[gn], g.swept_ids))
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
        for cid in ids:  # each claim's sensitivity and threshold over the columns it declares it reads
            sub = _subdesign(design, _claim_inputs(g, cid, names))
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
    if flips:
        from assc_verify._workers import default_workers
        from assc_verify.robustness.flips import ALWAYS, flip_points

        for c in res.claims:
            if not c.robust or c.id in ALWAYS:
                g = chosen[c.group][0]
                flipped, n = flip_points(
                    g,
                    c.id,
                    seed=seed,
                    settings=group_settings[c.group],
                    workers=1 if serial else (workers or default_workers()),
                    scheduler=None if serial else scheduler,
                )
                c.flip_points = [f.to_dict() for f in flipped]
                if progress:
                    print(f"flip points of {c.id}: {n} evaluations", file=sys.stderr)
    if figures and out is not None:
        for c in res.claims:
            if not c.robust:
                c.figure = verdict_map(res, c.id, Path(out) / f"robustness_{c.id.replace('.', '_')}.png").name
    if out is not None:
        (Path(out) / "robustness.json").write_text(json.dumps(res.to_dict(), indent=2) + "\n", encoding="utf-8")
    return res


def _group_inputs(g: Part, names: list[str]) -> set[str]:
    """The swept assumptions one group's swept claims read: their own, and the plant's kappas where it reads them."""
    return set(g.swept_inputs) | ({n for n in names if n.startswith("model.kappa")} if g.kappas else set())


def _claim_inputs(g: Part, cid: str, names: list[str]) -> set[str]:
    """The swept assumptions one claim declares it reads (``ClaimSpec.reads``), and the kappas where its part
    reads them."""
    return set(g.claim(cid).reads) | ({n for n in names if n.startswith("model.kappa")} if g.kappas else set())


def _subdesign(design: Design, keep: set[str]) -> Design:
    """The design restricted to the columns one claim reads (its sensitivity is taken over those)."""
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
        store_result(store / f"{key}.json", key, result)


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
                evaluate, g.judge, vals, seed, group_settings[gn], g.swept_ids, key=f"assc-verify-{k}", retries=3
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
    """A fragile claim's verdict at each point over its two most influential assumptions, of those it reads (one
    against the point's index when it reads only one)."""
    from assc_verify.drawing import plt, save_figure

    c = res.claim(cid)
    own = [s["assumption"] for s in c.sensitivity]  # the claim's own columns, most influential first
    sub = _subdesign(res.design, set(own))
    cols = [next(j for j, a in enumerate(sub.assumptions) if a.name == n) for n in own[:2]]
    vals = sub.values
    verdicts = [r["claims"][cid]["verdict"] for r in res.results[c.group]]
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    colours = {"confirmed": "tab:green", "refuted": "tab:red", "not checkable": "tab:grey"}
    # a claim that reads one assumption is drawn against the design point's index
    y_of = (lambda m: vals[m, cols[1]]) if len(cols) > 1 else (lambda m: np.flatnonzero(m))
    axes = [sub.assumptions[j] for j in cols]
    tips = {}
    for v in VERDICTS:  # one marker per point, in the order of the verdicts, each with its hover text
        m = np.array([x == v for x in verdicts])
        for k, idx in enumerate(np.flatnonzero(m) if cols else ()):
            one = np.zeros_like(m)
            one[idx] = True
            ax.scatter(vals[one, cols[0]], y_of(one), c=colours[v], label=v if k == 0 else None, s=28,
                       edgecolors="k", linewidths=0.3, gid=f"point-{idx}")  # fmt: skip
            where = ", ".join(f"{a.name} = {vals[idx, j]:.4g} {a.unit}" for a, j in zip(axes, cols, strict=True))
            tips[f"point-{idx}"] = f"design point {idx}: {where}: {v}"
    if len(axes) == 2:
        ax.scatter(
            [axes[0].default], [axes[1].default], marker="*", s=220, c="gold", edgecolors="k",
            label=f"default ({c.default_verdict})",
        )  # fmt: skip
    for a, line in zip(axes, (ax.axvline, ax.axhline), strict=False):
        if c.boundary_rule and c.boundary_rule["assumption"] == a.name:
            line(c.boundary_rule["threshold"], ls="--", c="k", lw=1)
    for k, a in enumerate(axes):
        (ax.set_xscale if k == 0 else ax.set_yscale)("log" if a.scale == "log" else "linear")
        (ax.set_xlabel if k == 0 else ax.set_ylabel)(f"{a.name} [{a.unit}]")
    if len(axes) == 1:
        ax.set_ylabel("design point")
    shares = ", ".join(f"{v} {x:.0%}" for v, x in c.shares.items())
    ax.set_title(f"{cid}: {shares} of {c.points} points", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    return save_figure(fig, path, dpi=110, tips=tips)
