"""Flip points, one assumption at a time: from the defaults, the value of each assumption a claim reads at which
its verdict flips, found by bisection on the claim's own evidence (its simulations, not the sweep's points).

For each assumption the search goes up and down from the default: to the end of the plausible range, and where
the verdict holds there, on to :data:`FACTOR` times beyond it (a flip just outside the range is found and named
as such).  For a pair of assumptions of the same kind across controllers (:data:`RATIO_PAIRS`) it does the same
for their ratio, their geometric mean held at the defaults'.  A value the parameter's own checks refuse (a
negative gain), or a run it cannot make (a warm-start simulation that diverges), ends the search in that
direction.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from assc_verify.claims.assumptions import Inputs, value_table
from assc_verify.errors import ArgumentTypeError, OptionError, ParameterError, ResourceError

FACTOR = 4.0
"""How far beyond the plausible range the search goes: the range's ends divided or multiplied by it (on a linear
range that would cross zero, its width times it - 1 beyond the end)."""

RATIO_PAIRS = (("assc.F", "asc.F"), ("assc.K2", "asc.beta0"))
"""Values of the same kind across the two controllers, whose ratio is searched as well: the adaptation gains and
the switching gains (ASSC's fuzzy post-gain K2, a stated value, and ASC's constant beta0)."""

ALWAYS = ("exp.period_stable", "exp.error_bounds")
"""Claims whose flip points are searched whether or not they are fragile over the ranges, and over the stated
values they read as well (the period, the gear ratio, ASSC's K): what it would take for the experiment to be
stable at the paper's period and within its error bounds, value by value."""


@dataclass(frozen=True)
class FlipPoint:
    """Where a claim's verdict flips, moving one assumption (or a ratio) from the defaults.

    Attributes:
        assumption: the name, or ``a / b`` for a ratio.
        value: the flip value (for a ratio, a / b) to the search's tolerance.
        inside_range: whether it lies inside the plausible range.
        direction: ``up`` or ``down`` from the default.
        verdict: the verdict past the flip point.
        default: the value at the defaults.
        unit: the assumption's unit (``1`` for a ratio).
        provenance: ``assumed``, or ``paper`` for a stated value (or a ratio with one), whose only plausible
            value is the one stated: a flip of it is never inside a plausible range.
    """

    assumption: str
    value: float
    inside_range: bool
    direction: str
    verdict: str
    default: float
    unit: str = "1"
    provenance: str = "assumed"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def text(self) -> str:
        return flip_text(self.to_dict())


def flip_text(flip: dict[str, Any]) -> str:
    """One flip point (:meth:`FlipPoint.to_dict`, as the sweep's JSON has it) in words, with its unit."""
    unit = "" if flip.get("unit", "1") in ("1", "") else f" {flip['unit']}"
    if flip.get("provenance", "assumed") == "paper" and " / " in flip["assumption"]:
        where = f"{flip['default']:.3g} at the defaults, one of them a value the paper states"
    elif flip.get("provenance", "assumed") == "paper":
        where = f"the paper's value is {flip['default']:.3g}{unit}"
    else:
        where = ("inside" if flip["inside_range"] else "outside") + " the plausible range"
    past = f"; {flip['verdict']} past it" if flip.get("verdict") else ""
    return f"{flip['assumption']} = {flip['value']:.3g}{unit} ({where}{past})"


def flips_text(flips: list[dict[str, Any]] | None) -> str:
    """What a claim's flip-point search found, as a clause for its summary ("" where it was not searched)."""
    if flips is None:
        return ""
    if not flips:
        return f"from the defaults no single assumption it reads flips it, inside its range or {FACTOR:g} times beyond"
    return "from the defaults, one assumption at a time, it flips at " + " and ".join(flip_text(f) for f in flips)


class _Search:
    """Evaluations of one claim's verdict at one moved point, cached."""

    def __init__(self, part: Any, cid: str, seed: int, settings: dict[str, Any]) -> None:
        self.part, self.cid, self.seed, self.settings = part, cid, seed, settings
        self.cache: dict[tuple[tuple[str, float], ...], str | None] = {}

    def verdict(self, values: dict[str, float]) -> str | None:
        key = tuple(sorted(values.items()))
        if key not in self.cache:
            try:
                # beyond the plausible range a run may end before the convergence time: its metrics are then
                # infinite and the rules' log ratios of them too, which only the verdict is read from here
                with np.errstate(divide="ignore", invalid="ignore"):
                    j = self.part.judge(Inputs(values), seed=self.seed, only=(self.cid,), **self.settings).get(self.cid)
                self.cache[key] = None if j is None else j.verdict
            except (ParameterError, ResourceError):  # a value refused, or a run it cannot make: the search ends
                self.cache[key] = None
        return self.cache[key]

    @property
    def evaluations(self) -> int:
        return len(self.cache)


def _ends(lo: float, hi: float, log: bool) -> tuple[float, float]:
    """The search's outer ends: the range's ends FACTOR times beyond."""
    if log or lo > 0:
        return lo / FACTOR, hi * FACTOR
    width = hi - lo
    return lo - (FACTOR - 1) * width, hi + (FACTOR - 1) * width


def _bisect(
    at: Any, inside: float, outside: float, default_verdict: str, log: bool, rtol: float
) -> tuple[float, str] | None:
    """The flip between ``inside`` (the default's verdict) and ``outside`` (another), to ``rtol`` of the
    bracket's start; None if ``outside`` gives no verdict."""
    far = at(outside)
    if far is None or far == default_verdict:
        return None
    a, b = (math.log(inside), math.log(outside)) if log else (inside, outside)
    width = abs(b - a)
    while abs(b - a) > rtol * max(width, 1e-300):
        m = 0.5 * (a + b)
        v = at(math.exp(m) if log else m)
        if v == default_verdict:
            a = m
        elif v is None:
            return None
        else:
            b, far = m, v
    x = 0.5 * (a + b)
    return (math.exp(x) if log else x), far


def _one_way(
    at: Any,
    default: float,
    lo: float,
    hi: float,
    log: bool,
    dv: str,
    rtol: float,
    name: str,
    direction: str,
    unit: str = "1",
    provenance: str = "assumed",
) -> FlipPoint | None:
    end = hi if direction == "up" else lo
    outer = _ends(lo, hi, log)[1 if direction == "up" else 0]
    for start, stop, inside in ((default, end, True), (end, outer, False)):
        if start == stop:
            continue
        v = at(stop)
        if v is None:
            return None
        if v != dv:
            found = _bisect(at, start, stop, dv, log, rtol)
            if found is None:
                return None
            stated = provenance == "paper"
            return FlipPoint(
                name,
                found[0],
                not stated and inside and lo <= found[0] <= hi,
                direction,
                found[1],
                default,
                unit,
                provenance,
            )
    return None


def _task(
    part: Any, cid: str, seed: int, settings: dict[str, Any], rtol: float, dv: str, task: tuple[str, ...]
) -> tuple[list[FlipPoint], int]:
    """One search (``("one", name)`` or ``("ratio", x, y)``), in a worker process: its flip points and how many
    evaluations of the evidence it took."""
    table = value_table()
    search = _Search(part, cid, seed, settings)
    out = []
    if task[0] == "one":
        name = task[1]
        a = table[name]

        def at(v: float) -> str | None:
            return search.verdict({name: v})

        for direction in ("up", "down"):
            fp = _one_way(
                at,
                float(a.default),
                float(a.low),
                float(a.high),
                a.scale == "log",
                dv,
                rtol,
                name,
                direction,
                a.unit,
                a.provenance,
            )
            if fp is not None:
                out.append(fp)
    else:
        x, y = task[1], task[2]
        ax, ay = table[x], table[y]
        g, r0 = math.sqrt(ax.default * ay.default), ax.default / ay.default

        def at_ratio(r: float) -> str | None:
            return search.verdict({x: g * math.sqrt(r), y: g / math.sqrt(r)})

        stated = "paper" if "paper" in (ax.provenance, ay.provenance) else "assumed"
        for direction in ("up", "down"):
            fp = _one_way(
                at_ratio, r0, ax.low / ay.high, ax.high / ay.low, True, dv, rtol, f"{x} / {y}", direction, "1", stated
            )
            if fp is not None:
                out.append(fp)
    return out, search.evaluations


def flip_points(
    part: Any,
    cid: str,
    *,
    seed: int = 0,
    settings: dict[str, Any] | None = None,
    rtol: float = 1e-2,
    workers: int = 1,
    dask: bool = False,
    scheduler: str | None = None,
    names: Sequence[str] | None = None,
) -> tuple[list[FlipPoint], int]:
    """The flip points of claim ``cid`` of ``part`` from the defaults, for each swept assumption it reads (and, for
    the claims of :data:`ALWAYS`, each stated value it reads) and each ratio of :data:`RATIO_PAIRS` it reads both
    of; with the number of evaluations of its evidence.

    Args:
        rtol: the bisection's tolerance, relative to the bracket (on the assumption's scale).
        workers: processes the searches (one per assumption or ratio) are spread over.
        dask: spread them over a local Dask cluster of ``workers`` single-threaded processes instead of the
            library's process pool (the sweep's machinery; the same flip points).
        scheduler: ``tcp://HOST:PORT`` of a running Dask scheduler to submit them to (implies ``dask``).
        names: search only these of the values it reads (and the ratios of those); default all.

    Raises:
        OptionError: a name in ``names`` the claim does not read.
    """
    from assc_verify._workers import WorkerPool

    spec = part.claim(cid)
    table = value_table()
    settings = dict(settings or {})
    if names is not None:
        if isinstance(names, str) or not all(isinstance(n, str) for n in names):
            raise ArgumentTypeError("names", names, "a sequence of the names of values the claim reads")
        unread = [n for n in names if n not in spec.reads]
        if unread:
            raise OptionError("names", unread[0], f"{cid} does not read it; it reads {', '.join(spec.reads)}")
    first = _Search(part, cid, seed, settings)
    dv = first.verdict({})  # in this process, before the workers start, so that they inherit its runs
    if dv is None:
        return [], first.evaluations
    swept = [r for r in spec.reads if r in table and table[r].swept]
    stated = [r for r in spec.reads if r in table and table[r].provenance == "paper" and not table[r].swept]
    tasks: list[tuple[str, ...]] = [("one", name) for name in swept]
    if cid in ALWAYS or names is not None:  # the stated values: for what it would take, or when named
        tasks += [("one", name) for name in stated]
    tasks += [("ratio", x, y) for x, y in RATIO_PAIRS if x in spec.reads and y in spec.reads]
    if names is not None:
        tasks = [t for t in tasks if all(n in names for n in t[1:])]
    args = [(part, cid, seed, settings, rtol, dv, t) for t in tasks]
    if not tasks:
        done: list[tuple[list[FlipPoint], int]] = []
    elif dask or scheduler is not None:
        from assc_verify.cluster import dask_client

        with dask_client(min(workers, len(tasks)), scheduler) as (client, _where):
            done = client.gather(client.map(_task, *zip(*args, strict=True), pure=False, retries=2))
    else:
        with WorkerPool(min(workers, len(tasks))) as pool:
            done = list(pool.map(_task, *zip(*args, strict=True)))
    out = [fp for fps, _n in done for fp in fps]
    return out, first.evaluations + sum(n for _fps, n in done)
